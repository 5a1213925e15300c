# firmware/app: the daemon, touchshelld.
touchshell_library(touchshell_app LAYER app
  SOURCES daemon.cpp device_probe.cpp notify.cpp
  PUBLIC_DEPS touchshell_core
  PRIVATE_DEPS touchshell_sim Threads::Threads PkgConfig::LIBSYSTEMD)

add_executable(touchshelld touchshelld.cpp)
target_link_libraries(touchshelld PRIVATE touchshell_app CLI11::CLI11 touchshell_warnings)
