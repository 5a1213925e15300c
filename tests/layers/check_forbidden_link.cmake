# Configures a throw-away project that uses touchshell's layer table and makes a `calib`
# library link a `sim` library. The configure must fail with the layer-rule message.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}/src")
file(WRITE "${WORK_DIR}/src/a.cpp" "int a() { return 1; }\n")
file(WRITE "${WORK_DIR}/src/CMakeLists.txt" "
cmake_minimum_required(VERSION 3.25)
project(layer_check LANGUAGES CXX)
add_library(touchshell_warnings INTERFACE)
include(\"${SOURCE_DIR}/cmake/TouchshellLayers.cmake\")
touchshell_library(fake_calib LAYER calib SOURCES a.cpp)
touchshell_library(fake_sim LAYER sim SOURCES a.cpp)
# A plain link, to a target defined after: only the final check can see it.
target_link_libraries(fake_calib PRIVATE fake_sim)
touchshell_check_layers()
")
execute_process(
  COMMAND ${CMAKE_COMMAND} -S "${WORK_DIR}/src" -B "${WORK_DIR}/build"
  RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(result EQUAL 0)
  message(FATAL_ERROR "configure succeeded although calib links sim")
endif()
if(NOT err MATCHES "layer rule: fake_calib \\(layer calib\\) may not link fake_sim \\(layer sim\\)")
  message(FATAL_ERROR "configure failed for another reason:\n${err}")
endif()
message(STATUS "calib -> sim was rejected as it should be")
