# Third-party libraries, all from Debian 12 packages (toolchain/debian-packages.txt).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc calib3d imgcodecs aruco)
# Eigen's unsupported modules (Levenberg-Marquardt) come with libeigen3-dev.
find_package(embree 3 REQUIRED)
find_package(tinyobjloader REQUIRED)  # Debian 12: 2.0.0rc10, whose version string CMake cannot compare
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of the lookup table file
find_package(TinyGLTF REQUIRED)  # Debian ships it as a shared library
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo>=0.31)  # TUIO over OSC/UDP
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)        # rendering: EGL (surfaceless offscreen)
pkg_check_modules(GLESV2 REQUIRED IMPORTED_TARGET glesv2)  # rendering: OpenGL ES 3
pkg_check_modules(GBM REQUIRED IMPORTED_TARGET gbm)        # rendering: KMS output's buffers
pkg_check_modules(LIBDRM REQUIRED IMPORTED_TARGET libdrm)  # rendering: KMS modesetting and page flips
pkg_check_modules(ESPEAK_NG REQUIRED IMPORTED_TARGET espeak-ng)  # the patient's voice
pkg_check_modules(LIBSYSTEMD REQUIRED IMPORTED_TARGET libsystemd)  # sd_notify: READY, WATCHDOG
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3>=3.35)  # the store (partial indexes, upserts)
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)      # blobs' hashes, the instructor's password
pkg_check_modules(MICROHTTPD REQUIRED IMPORTED_TARGET libmicrohttpd>=0.9.75)  # the web API's server (HTTP and TLS)
pkg_check_modules(GNUTLS REQUIRED IMPORTED_TARGET gnutls)  # the box's own TLS certificate
pkg_check_modules(JEMALLOC REQUIRED IMPORTED_TARGET jemalloc>=5)  # the daemon's malloc: little fragmentation (docs/appliance.md#memory)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib>=0.11)  # the tests' HTTP client
