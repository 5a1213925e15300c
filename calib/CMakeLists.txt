# calib: calibration. Uses the core and the device interfaces only, never a backend or the
# simulator (cmake/TouchshellLayers.cmake).
touchshell_library(touchshell_calib LAYER calib
  SOURCES src/camera_calibration.cpp src/camera_capture.cpp src/camera_files.cpp src/patterns.cpp src/scan_capture.cpp src/capture_files.cpp src/guided_capture.cpp src/live_capture.cpp src/circle_decoding.cpp src/triangulation.cpp src/surface.cpp src/scan.cpp src/gray_code.cpp src/projector_calibration.cpp src/lut_builder.cpp src/calibration_stage2.cpp src/exports.cpp
  PUBLIC_DEPS touchshell_core touchshell_devices opencv_core
  PRIVATE_DEPS opencv_calib3d opencv_imgproc opencv_imgcodecs opencv_aruco TinyGLTF::TinyGLTF)
