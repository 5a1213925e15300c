# libFuzzer targets, built when TOUCHSHELL_FUZZ is on (toolchain/dev.sh fuzz).
add_executable(lut_fuzzer lut_fuzzer.cpp)
target_link_libraries(lut_fuzzer PRIVATE touchshell_core touchshell_warnings)
target_link_options(lut_fuzzer PRIVATE -fsanitize=fuzzer)

add_executable(lut_seed lut_seed.cpp)
target_link_libraries(lut_seed PRIVATE touchshell_calib touchshell_warnings)
target_include_directories(lut_seed PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")
