# firmware/render: EGL contexts and drawing through the virtual projector. Uses the core only.
touchshell_library(touchshell_render LAYER render
  SOURCES src/gl_context.cpp src/projector_renderer.cpp
  PUBLIC_DEPS touchshell_core opencv_core
  PRIVATE_DEPS opencv_imgproc PkgConfig::EGL PkgConfig::GLESV2)
