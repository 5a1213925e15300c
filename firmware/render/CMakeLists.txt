# firmware/render: EGL contexts and drawing through the virtual projector. Uses the core only.
touchshell_library(touchshell_render LAYER render
  SOURCES src/gl_context.cpp src/projector_renderer.cpp src/render_loop.cpp src/display_mode.cpp
  PUBLIC_DEPS touchshell_core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs PkgConfig::EGL PkgConfig::GLESV2)
