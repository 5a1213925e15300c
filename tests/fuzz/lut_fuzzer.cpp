// The lookup table loader against arbitrary bytes: it must answer with a table or an error,
// never crash, read out of bounds or hang. Runs under libFuzzer with ASan and UBSan:
//   toolchain/dev.sh fuzz [seconds]
// Seed: a small valid table from lut_seed. Left alone, nearly every mutation dies at the
// checksum; so inputs whose last byte is odd get their checksum rewritten first, and their
// damage reaches every layout check behind it.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "touchshell/core/lookup_table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint8_t> bytes(data, data + size);
  if (size > 0 && (data[size - 1] & 1) != 0) bytes = touchshell::with_matching_checksum(bytes);
  auto lut = touchshell::LookupTable::parse(bytes, "fuzz");
  if (!lut) return 0;
  // A table that loads must answer every query within bounds.
  const auto p = lut->projector_size();
  for (int y = -1; y <= p.height; y += 37) {
    for (int x = -1; x <= p.width; x += 41) (void)lut->projector_at({x + 0.5, y + 0.25});
  }
  for (int c = 0; c < lut->camera_count(); ++c) {
    const auto s = lut->camera_size(c);
    for (int y = 0; y < s.height; y += 29) (void)lut->camera_at(c, {s.width / 2.0, y + 0.5});
  }
  (void)lut->nearest({0, 0, 300}, 5.0f);
  return 0;
}
