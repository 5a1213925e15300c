#pragma once
// The parsers' fuzz targets. Each takes arbitrary bytes as one input of its parser and must
// answer with a value or an error: never crash, leak, read out of bounds, overflow or hang.
// libFuzzer drives them under ASan and UBSan (the <name>_fuzzer programs:
// `toolchain/dev.sh fuzz NAME [seconds]`), and the regular test build replays their saved
// corpora (tests/fuzz/corpus/<name>/, FuzzCorpus.*) so that CI runs every saved input.
// Each returns whether its parser accepted the input.

#include <cstddef>
#include <cstdint>
#include <span>

namespace touchshell::fuzz {

bool board_file(const uint8_t* data, size_t size);   // a board file (JSON), as load_board reads it
bool mesh_file(const uint8_t* data, size_t size);    // the first byte picks OBJ or PLY; the rest is the file
bool case_file(const uint8_t* data, size_t size);    // a case file (JSON)
bool findings_body(const uint8_t* data, size_t size);  // PUT /api/findings's body
bool settings_body(const uint8_t* data, size_t size);  // PUT /api/settings's body
bool frame_index(const uint8_t* data, size_t size);  // a recording's frames.csv
bool scenario_file(const uint8_t* data, size_t size);  // a sim scenario (JSON)
bool gltf_file(const uint8_t* data, size_t size);      // a head as a glTF binary (.glb)

struct Target {
  const char* name;
  bool (*run)(const uint8_t* data, size_t size);
};
std::span<const Target> targets();

}  // namespace touchshell::fuzz
