// One parser under libFuzzer: TOUCHSHELL_FUZZ_TARGET names it (tests/fuzz/CMakeLists.txt
// builds one program per target).
#include "parser_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)touchshell::fuzz::TOUCHSHELL_FUZZ_TARGET(data, size);
  return 0;
}
