# CMake toolchain file: touchshell for aarch64 (arm64) Linux, built on an amd64 Debian 12 host
# with Debian's cross compiler (g++-aarch64-linux-gnu) against a sysroot folder of Debian 12's
# arm64 packages (toolchain/cross-aarch64.sh makes both; the lists are in
# toolchain/debian-packages-arm64.txt).
#
#   cmake -S . -B build-aarch64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=toolchain/aarch64.cmake \
#         [-DTOUCHSHELL_AARCH64_SYSROOT=/path/to/sysroot]
#
# The sysroot defaults to build-aarch64-sysroot/root in the checkout (cross-aarch64.sh's
# cache), or $TOUCHSHELL_AARCH64_SYSROOT. Programs built here run on this host under
# qemu-aarch64 (CMAKE_CROSSCOMPILING_EMULATOR): gtest_discover_tests and ctest use it.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

# try_compile projects read this file again: hand them the sysroot.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES TOUCHSHELL_AARCH64_SYSROOT)
if(NOT TOUCHSHELL_AARCH64_SYSROOT)
  if(DEFINED ENV{TOUCHSHELL_AARCH64_SYSROOT})
    set(TOUCHSHELL_AARCH64_SYSROOT "$ENV{TOUCHSHELL_AARCH64_SYSROOT}")
  else()
    get_filename_component(TOUCHSHELL_AARCH64_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../build-aarch64-sysroot/root" ABSOLUTE)
  endif()
endif()
set(TOUCHSHELL_AARCH64_SYSROOT "${TOUCHSHELL_AARCH64_SYSROOT}" CACHE PATH "The arm64 sysroot (toolchain/cross-aarch64.sh)")
if(NOT EXISTS "${TOUCHSHELL_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu")
  message(FATAL_ERROR "aarch64.cmake: no arm64 sysroot at ${TOUCHSHELL_AARCH64_SYSROOT}; "
                      "make it with toolchain/cross-aarch64.sh --sysroot-only")
endif()
set(_sysroot "${TOUCHSHELL_AARCH64_SYSROOT}")

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_SYSROOT "${_sysroot}")

# Headers, libraries and CMake packages only from the sysroot; programs (pkg-config, the
# code generators) from the host.
set(CMAKE_FIND_ROOT_PATH "${_sysroot}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The linker resolves the libraries' own dependencies (libopencv_core needs liblapack, ...)
# in the sysroot, not on the host.
set(_rpath_link "-Wl,-rpath-link,${_sysroot}/usr/lib/aarch64-linux-gnu:${_sysroot}/lib/aarch64-linux-gnu")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_rpath_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_rpath_link}")
set(CMAKE_MODULE_LINKER_FLAGS_INIT "${_rpath_link}")

# pkg-config: the sysroot's .pc files only, their -I and -L prefixed with the sysroot.
set(ENV{PKG_CONFIG_LIBDIR} "${_sysroot}/usr/lib/aarch64-linux-gnu/pkgconfig:${_sysroot}/usr/lib/pkgconfig:${_sysroot}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${_sysroot}")
set(ENV{PKG_CONFIG_PATH} "")

# Run aarch64 programs on the host: qemu-aarch64 with the sysroot as its library prefix.
find_program(TOUCHSHELL_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${TOUCHSHELL_QEMU_AARCH64};-L;${_sysroot}")

# The Debian package (cmake/TouchshellPackaging.cmake): arm64, its Depends from
# dpkg-shlibdeps against the sysroot's libraries and the package database that
# cross-aarch64.sh wrote beside the sysroot.
set(TOUCHSHELL_DEBIAN_ARCHITECTURE arm64)
set(TOUCHSHELL_DEBIAN_GNU_TYPE aarch64-linux-gnu)
get_filename_component(TOUCHSHELL_SHLIBDEPS_ADMINDIR "${_sysroot}/../admindir" ABSOLUTE)
