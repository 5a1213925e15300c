cmake_minimum_required(VERSION 3.25)
project(touchshell VERSION 0.1.0 DESCRIPTION "Touch sensing for rear-projection shells" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Release by default, at -O2 (what every figure in the docs was measured at; -O3 only makes
# the build longer). Debug information doubled the compile time of the heavier files on two
# cores, so it is asked for: TOUCHSHELL_BUILD_TYPE=RelWithDebInfo toolchain/dev.sh ...
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
string(REPLACE "-O3" "-O2" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(TouchshellOptions)   # warnings, sanitizers, hardware backend switches
include(TouchshellLayers)    # the layer table of DESIGN.md §3, checked at configure time
include(TouchshellDependencies)

# Test data that nobody here made (../shared/data): tests that need it fail in CI when
# it is missing, and skip with a message elsewhere.
set(TOUCHSHELL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Folder with data/meshes (igea.obj, suzanne.obj)")

add_subdirectory(firmware/core)
add_subdirectory(firmware/devices)
add_subdirectory(firmware/hw)
add_subdirectory(firmware/sim)
add_subdirectory(calib)
add_subdirectory(firmware/sense)
add_subdirectory(firmware/render)
add_subdirectory(firmware/patient)
add_subdirectory(firmware/eval)
add_subdirectory(firmware/store)
add_subdirectory(firmware/web)
add_subdirectory(firmware/app)
add_subdirectory(firmware/cli)

include(TouchshellPackaging)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(TOUCHSHELL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
option(TOUCHSHELL_BENCHMARKS "Build the Google Benchmark programs" ON)
if(TOUCHSHELL_BENCHMARKS)
  add_subdirectory(bench)
endif()

touchshell_check_layers()
touchshell_print_summary()
