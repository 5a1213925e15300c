// The camera pixels' grids answer exactly what the lookup table answers, at every pixel of
// every camera of the sim rig's true table, in a fraction of the table's size.
#include "touchshell/sense/camera_to_projector.h"

#include <gtest/gtest.h>

#include "sim_bench.h"

namespace touchshell::sense {
namespace {

using testing_rig::bench;

TEST(CameraToProjector, AnswersWhatTheTableAnswersAtEveryPixel) {
  const LookupTable& lut = *bench().lut;
  size_t bytes = 0, entries = 0;
  for (int c = 0; c < lut.camera_count(); ++c) {
    SCOPED_TRACE(c);
    const CameraToProjector& pixels = bench().pixels[static_cast<size_t>(c)];
    const ImageSize size = lut.camera_size(c);
    ASSERT_EQ(pixels.size().width, size.width);
    ASSERT_EQ(pixels.size().height, size.height);
    size_t mismatches = 0, found = 0;
    for (int y = -1; y <= size.height; ++y) {
      for (int x = -1; x <= size.width; ++x) {
        const auto want = lut.camera_pro2(c, x, y);
        const auto got = pixels.at(x, y);
        found += got.has_value();
        if (want.has_value() != got.has_value() ||
            (want && (want->pro2 != got->pro2 || want->confidence != got->confidence))) {
          ++mismatches;
        }
      }
    }
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(found, lut.camera_entries(c));
    entries += found;
    bytes += pixels.bytes();
  }
  // Six bytes a pixel of each row's span, where the table holds 28 a pixel with an entry
  // and its bitmap: measured 2.9 MB for the four cameras (473,490 entries); the bound is 4.4.
  RecordProperty("bytes", static_cast<int>(bytes));
  std::printf("camera grids: %zu bytes for %zu entries\n", bytes, entries);
  EXPECT_LT(bytes, entries * 28 / 3);
}

}  // namespace
}  // namespace touchshell::sense
