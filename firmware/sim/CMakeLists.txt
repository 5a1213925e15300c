# firmware/sim: the simulated rig (device backends plus ground truth). Only the daemon,
# evaluation code and tests may link it.
touchshell_library(touchshell_sim LAYER sim
  SOURCES src/camera_clock.cpp src/jig_script.cpp src/printed_board.cpp src/rig.cpp src/rig_render.cpp src/scenario.cpp src/shells.cpp
  PUBLIC_DEPS touchshell_core touchshell_devices opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_aruco)
