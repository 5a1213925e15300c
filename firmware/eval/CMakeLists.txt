# firmware/eval: evaluation against the simulator's truth. The only code besides tests that
# may read it.
touchshell_library(touchshell_eval LAYER eval
  SOURCES src/calibration_eval.cpp src/touch_eval.cpp src/render_eval.cpp src/frame_set_timing.cpp
  PUBLIC_DEPS touchshell_calib touchshell_sim touchshell_sense touchshell_render
  PRIVATE_DEPS opencv_imgproc)
