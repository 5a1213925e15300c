# firmware/hw: the real device backends (DESIGN.md §3, layer devices). The logic of each
# (format negotiation, conversion, timestamps, retries, reconnects, replay) is always built
# and tested; the calls into a library are built when that library is (TouchshellOptions).
set(_hw_sources
  src/backoff.cpp src/retry.cpp src/v4l2_format.cpp src/v4l2_camera.cpp src/replay_camera.cpp
  src/gpio_role.cpp src/hardware_devices.cpp src/user_space_v4l2.cpp src/libcamera_stream.cpp src/libcamera_camera.cpp
  src/v4l2_enumerate.cpp src/camera_inventory.cpp src/pwm_trigger.cpp)
set(_hw_libs)
# Each library's calls: built on it when TouchshellOptions found it, else a stand-in that
# says the library is missing.
macro(touchshell_hw_backend option real stand_in library)
  if(${option})
    list(APPEND _hw_sources ${real})
    list(APPEND _hw_libs ${library})
  else()
    list(APPEND _hw_sources ${stand_in})
  endif()
endmacro()
touchshell_hw_backend(TOUCHSHELL_WITH_V4L2 src/system_v4l2_device.cpp src/no_v4l2_device.cpp PkgConfig::TS_V4L2)
touchshell_hw_backend(TOUCHSHELL_WITH_LIBCAMERA src/system_libcamera.cpp src/no_libcamera.cpp PkgConfig::TS_LIBCAMERA)
touchshell_hw_backend(TOUCHSHELL_WITH_GPIOD src/gpiod_line.cpp src/no_gpiod_line.cpp PkgConfig::TS_GPIOD)
touchshell_hw_backend(TOUCHSHELL_WITH_ALSA src/alsa_output.cpp src/no_alsa_output.cpp PkgConfig::TS_ALSA)
touchshell_library(touchshell_hw LAYER hw
  SOURCES ${_hw_sources}
  PUBLIC_DEPS touchshell_core touchshell_devices opencv_core
  PRIVATE_DEPS opencv_imgcodecs ${_hw_libs})
