#pragma once
// An OpenGL ES 3 context for rendering without a display: EGL on Mesa's surfaceless platform
// (llvmpipe in CI, the GPU's driver on the box), drawing into framebuffer objects. The KMS
// output (kms_output.h) makes its own context on GBM.
//
// A context is current on the thread that created it; create, use and destroy it on the
// render thread.

#include <memory>
#include <string>

#include "touchshell/core/result.h"

namespace touchshell::render {

class GlContext {
 public:
  static Result<std::unique_ptr<GlContext>> create_offscreen();
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  const std::string& renderer() const { return renderer_; }  // GL_RENDERER, e.g. "llvmpipe (...)"
  const std::string& version() const { return version_; }

 private:
  GlContext() = default;
  void* display_ = nullptr;  // EGLDisplay
  void* context_ = nullptr;  // EGLContext
  std::string renderer_, version_;
};

// Waits until every GL command issued has finished (for timing).
Status gl_finish();

// EGL's name for an eglGetError() code, e.g. "EGL_BAD_MATCH".
std::string egl_error_name(int egl_error);

// The GL error state after `call`, as an error naming it (then the state is clear).
Status gl_check(const char* call);

}  // namespace touchshell::render
