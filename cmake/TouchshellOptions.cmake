# Build switches: warnings, sanitizers, and the hardware backends.

option(TOUCHSHELL_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
set(TOUCHSHELL_SANITIZE "" CACHE STRING
    "Comma-separated sanitizers: address, undefined (empty: none)")

# Compiler flags for every touchshell target (not for third-party code). Not
# -Wnull-dereference: GCC 12 reports false positives from libstdc++ inlined into CLI11.
add_library(touchshell_warnings INTERFACE)
target_compile_options(touchshell_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
  -Woverloaded-virtual -Wimplicit-fallthrough -Wformat=2
  $<$<BOOL:${TOUCHSHELL_WERROR}>:-Werror>)

if(TOUCHSHELL_SANITIZE)
  string(REPLACE "," ";" _sanitizers "${TOUCHSHELL_SANITIZE}")
  foreach(_s IN LISTS _sanitizers)
    if(NOT _s MATCHES "^(address|undefined)$")
      message(FATAL_ERROR "TOUCHSHELL_SANITIZE: unknown sanitizer '${_s}' (use address, undefined)")
    endif()
  endforeach()
  string(REPLACE ";" "," _sanitize_flag "${_sanitizers}")
  add_compile_options(-fsanitize=${_sanitize_flag} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${_sanitize_flag})
endif()

# Fuzzing (clang only): instrument every touchshell library for libFuzzer and build the
# fuzz targets in tests/fuzz. toolchain/dev.sh fuzz makes such a build.
option(TOUCHSHELL_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
if(TOUCHSHELL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TOUCHSHELL_FUZZ needs clang (CXX=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# The daemon's malloc: jemalloc (docs/appliance.md#memory), but glibc's under a sanitizer,
# which brings its own malloc. The tests that read the daemon's status check which.
if(TOUCHSHELL_SANITIZE OR TOUCHSHELL_FUZZ)
  set(TOUCHSHELL_DAEMON_ALLOCATOR glibc)
else()
  set(TOUCHSHELL_DAEMON_ALLOCATOR jemalloc)
endif()

# Hardware backends. Each defaults to ON when its library is found, and can be switched
# off; switching one ON without its library is a configure error, not a silent skip.
find_package(PkgConfig REQUIRED)
set(TOUCHSHELL_HW_BACKENDS V4L2 LIBCAMERA GPIOD KMS ALSA)
set(_pkg_V4L2 libv4l2)
set(_pkg_LIBCAMERA libcamera)
set(_pkg_GPIOD "libgpiod>=1.6")
set(_pkg_KMS "libdrm;gbm")
set(_pkg_ALSA alsa)
foreach(_backend IN LISTS TOUCHSHELL_HW_BACKENDS)
  pkg_check_modules(TS_${_backend} QUIET IMPORTED_TARGET ${_pkg_${_backend}})
  option(TOUCHSHELL_WITH_${_backend} "Build the ${_backend} backend" ${TS_${_backend}_FOUND})
  if(TOUCHSHELL_WITH_${_backend} AND NOT TS_${_backend}_FOUND)
    message(FATAL_ERROR "TOUCHSHELL_WITH_${_backend}=ON but pkg-config finds no "
                        "'${_pkg_${_backend}}'; run toolchain/setup-host.sh or switch it off")
  endif()
endforeach()

function(touchshell_print_summary)
  message(STATUS "touchshell ${PROJECT_VERSION}: build type ${CMAKE_BUILD_TYPE}, "
                 "werror ${TOUCHSHELL_WERROR}, sanitizers '${TOUCHSHELL_SANITIZE}'")
  foreach(_backend IN LISTS TOUCHSHELL_HW_BACKENDS)
    message(STATUS "  hardware backend ${_backend}: ${TOUCHSHELL_WITH_${_backend}}")
  endforeach()
endfunction()
