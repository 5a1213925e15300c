# firmware/devices: the device interfaces (camera, projector, GPIO, clock) that calibration
# and the daemon program against. Backends live in firmware/hw (real) and firmware/sim.
touchshell_library(touchshell_devices LAYER devices
  SOURCES src/camera_source.cpp src/camera_trigger.cpp src/clock.cpp src/device_set.cpp src/ir_mode.cpp
  PUBLIC_DEPS touchshell_core opencv_core)
