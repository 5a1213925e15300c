# firmware/sense: touch sensing from IR frames and the lookup table. Uses the core only,
# never the simulator (cmake/TouchshellLayers.cmake).
touchshell_library(touchshell_sense LAYER sense
  SOURCES src/segmentation.cpp src/camera_to_projector.cpp src/fusion.cpp src/tracking.cpp src/engine.cpp src/pipeline.cpp src/frame_pairing.cpp src/tuio.cpp
  PUBLIC_DEPS touchshell_core opencv_core
  PRIVATE_DEPS opencv_imgproc PkgConfig::LIBLO)
