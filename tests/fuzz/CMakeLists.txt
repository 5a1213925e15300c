# libFuzzer targets, built when TOUCHSHELL_FUZZ is on (toolchain/dev.sh fuzz).
add_executable(lut_fuzzer lut_fuzzer.cpp)
target_link_libraries(lut_fuzzer PRIVATE touchshell_core touchshell_warnings)
target_link_options(lut_fuzzer PRIVATE -fsanitize=fuzzer)

add_executable(lut_seed lut_seed.cpp)
target_link_libraries(lut_seed PRIVATE touchshell_calib touchshell_warnings)
target_include_directories(lut_seed PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")

# The parsers (parser_targets.h): one program each, <name>_fuzzer.
add_library(touchshell_parser_targets STATIC parser_targets.cpp)
target_link_libraries(touchshell_parser_targets PUBLIC touchshell_core touchshell_patient touchshell_hw touchshell_web touchshell_sim touchshell_render
  touchshell_warnings)
foreach(target board mesh case findings settings frame_index scenario gltf)
  set(entry "${target}")
  if(target STREQUAL "board" OR target STREQUAL "mesh" OR target STREQUAL "case" OR target STREQUAL "scenario" OR target STREQUAL "gltf")
    set(entry "${target}_file")
  elseif(target STREQUAL "findings" OR target STREQUAL "settings")
    set(entry "${target}_body")
  endif()
  add_executable(${target}_fuzzer parser_fuzzer.cpp)
  target_compile_definitions(${target}_fuzzer PRIVATE TOUCHSHELL_FUZZ_TARGET=${entry})
  target_link_libraries(${target}_fuzzer PRIVATE touchshell_parser_targets)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer)
endforeach()
