# firmware/render: EGL contexts (surfaceless, GBM/KMS), drawing through the virtual projector,
# the head content (glTF, the default head's generator, fitting to the scan). Uses the core only.
touchshell_library(touchshell_render LAYER render
  SOURCES src/gl_context.cpp src/projector_renderer.cpp src/render_loop.cpp src/display_mode.cpp src/kms_output.cpp
          src/head_content.cpp src/head_generator.cpp src/gltf_content.cpp src/gltf_image.cpp src/content_fit.cpp src/face_landmarks.cpp src/scene.cpp
  PUBLIC_DEPS touchshell_core opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_imgcodecs PkgConfig::EGL PkgConfig::GLESV2 PkgConfig::GBM PkgConfig::LIBDRM TinyGLTF::TinyGLTF)
