# firmware/hw: the real device backends (DESIGN.md §3, layer devices). The logic of each
# (format negotiation, conversion, timestamps, retries, reconnects, replay) is always built
# and tested; the calls into a library are built when that library is (TouchshellOptions).
set(_hw_sources
  src/backoff.cpp src/retry.cpp src/v4l2_format.cpp src/v4l2_camera.cpp src/replay_camera.cpp
  src/gpio_role.cpp src/hardware_devices.cpp src/user_space_v4l2.cpp src/libcamera_stream.cpp src/libcamera_camera.cpp
  src/v4l2_enumerate.cpp src/camera_inventory.cpp src/pwm_trigger.cpp)
set(_hw_libs)
if(TOUCHSHELL_WITH_V4L2)
  list(APPEND _hw_sources src/system_v4l2_device.cpp)
  list(APPEND _hw_libs PkgConfig::TS_V4L2)
else()
  list(APPEND _hw_sources src/no_v4l2_device.cpp)
endif()
if(TOUCHSHELL_WITH_LIBCAMERA)
  list(APPEND _hw_sources src/system_libcamera.cpp)
  list(APPEND _hw_libs PkgConfig::TS_LIBCAMERA)
else()
  list(APPEND _hw_sources src/no_libcamera.cpp)
endif()
if(TOUCHSHELL_WITH_GPIOD)
  list(APPEND _hw_sources src/gpiod_line.cpp)
  list(APPEND _hw_libs PkgConfig::TS_GPIOD)
else()
  list(APPEND _hw_sources src/no_gpiod_line.cpp)
endif()
if(TOUCHSHELL_WITH_ALSA)
  list(APPEND _hw_sources src/alsa_output.cpp)
  list(APPEND _hw_libs PkgConfig::TS_ALSA)
else()
  list(APPEND _hw_sources src/no_alsa_output.cpp)
endif()
touchshell_library(touchshell_hw LAYER hw
  SOURCES ${_hw_sources}
  PUBLIC_DEPS touchshell_core touchshell_devices opencv_core
  PRIVATE_DEPS opencv_imgcodecs ${_hw_libs})
