#include "touchshell/render/kms_output.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GLES3/gl3.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <gbm.h>
#include <poll.h>
#include <unistd.h>
#include <xf86drm.h>
#include <xf86drmMode.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "touchshell/core/log.h"
#include "touchshell/render/gl_context.h"

namespace touchshell::render {
namespace {

constexpr std::chrono::milliseconds kFlipTimeout{1000};

spdlog::logger& logger() { return log::category("render"); }

// --- Errors: each names the call and the device ---


Error egl_failure(const std::string& call) {
  return make_error(fmt::format("render: {} failed: {}", call, egl_error_name(eglGetError())));
}

// For libdrm calls that return a pointer (NULL with errno set) or -1 with errno.
Error errno_failure(const std::string& call, std::string hint = {}) {
  const int e = errno;
  if (hint.empty() && (e == EACCES || e == EPERM)) hint = "is another program (a compositor, X) the DRM master? is the user in group video?";
  return make_error(fmt::format("render: {} failed: {}{}", call, std::strerror(e), hint.empty() ? "" : " (" + hint + ")"));
}

// For libdrm calls that return a negative errno.
Error drm_failure(const std::string& call, int ret) {
  if (ret < 0) errno = -ret;
  return errno_failure(call);
}

struct DrmFree {
  void operator()(drmModeRes* p) const { drmModeFreeResources(p); }
  void operator()(drmModeConnector* p) const { drmModeFreeConnector(p); }
  void operator()(drmModeEncoder* p) const { drmModeFreeEncoder(p); }
};
template <class T>
using DrmPtr = std::unique_ptr<T, DrmFree>;

// A buffer's framebuffer, kept on the buffer (gbm_bo_set_user_data) so that each of the
// surface's few buffers is added once; removed when GBM frees the buffer.
struct Framebuffer {
  int fd = -1;
  uint32_t id = 0;
};

void destroy_framebuffer(gbm_bo*, void* data) {
  auto* fb = static_cast<Framebuffer*>(data);
  if (fb->id != 0) drmModeRmFB(fb->fd, fb->id);
  delete fb;
}

std::string describe(const std::vector<ConnectorState>& connectors) {
  if (connectors.empty()) return "the device has no connectors";
  std::string out = "the connectors are ";
  for (size_t i = 0; i < connectors.size(); ++i) {
    if (i > 0) out += ", ";
    out += fmt::format("{} ({})", connectors[i].name, connectors[i].connected ? "connected" : "disconnected");
  }
  return out;
}

}  // namespace

// --- Pure parts ---

std::string connector_name(uint32_t connector_type, uint32_t connector_type_id) {
  const char* type = drmModeGetConnectorTypeName(connector_type);
  if (type == nullptr) return fmt::format("Unknown{}-{}", connector_type, connector_type_id);
  return fmt::format("{}-{}", type, connector_type_id);
}

DisplayMode display_mode_from(const drmModeModeInfo& mode) {
  DisplayMode m;
  m.width = mode.hdisplay;
  m.height = mode.vdisplay;
  m.preferred = (mode.type & DRM_MODE_TYPE_PREFERRED) != 0;
  m.name.assign(mode.name, strnlen(mode.name, sizeof mode.name));
  // drm_mode_vrefresh(): pixels per second over pixels per frame; an interlaced mode shows a
  // field (half the lines) per refresh, a doublescan one shows each line twice.
  if (mode.htotal != 0 && mode.vtotal != 0) {
    double numerator = mode.clock * 1000.0;  // clock is in kHz
    double denominator = static_cast<double>(mode.htotal) * mode.vtotal;
    if ((mode.flags & DRM_MODE_FLAG_INTERLACE) != 0) numerator *= 2;
    if ((mode.flags & DRM_MODE_FLAG_DBLSCAN) != 0) denominator *= 2;
    if (mode.vscan > 1) denominator *= mode.vscan;
    m.refresh_hz = numerator / denominator;
  }
  return m;
}

Result<size_t> choose_connector(const std::vector<ConnectorState>& connectors, const std::string& requested) {
  if (requested.empty()) {
    for (size_t i = 0; i < connectors.size(); ++i) {
      if (connectors[i].connected) return i;
    }
    return make_error(fmt::format("no connector is connected (is the projector plugged in and on?); {}", describe(connectors)));
  }
  for (size_t i = 0; i < connectors.size(); ++i) {
    if (connectors[i].name != requested) continue;
    if (connectors[i].connected) return i;
    return make_error(fmt::format("connector {} is not connected (is the projector plugged in and on?); {}", requested, describe(connectors)));
  }
  return make_error(fmt::format("no connector {}; {}", requested, describe(connectors)));
}

// --- The output ---

struct KmsOutput::State {
  std::string device;
  int fd = -1;
  std::string connector;
  uint32_t connector_id = 0, crtc_id = 0;
  drmModeModeInfo mode_info{};
  DisplayMode mode;
  std::string mode_reason;
  drmModeCrtc* saved_crtc = nullptr;  // what the CRTC showed before, put back at the end
  gbm_device* gbm = nullptr;
  gbm_surface* surface = nullptr;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  EGLSurface egl_surface = EGL_NO_SURFACE;
  bool mode_set = false;       // drmModeSetCrtc done: the display shows our buffers
  gbm_bo* shown = nullptr;     // on screen, locked
  gbm_bo* pending = nullptr;   // flipped to, on screen at the flip event, locked
  bool flip_pending = false;

  State() = default;
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  ~State();

  Status wait_for_flip();
  Result<uint32_t> framebuffer_for(gbm_bo* bo);
  std::string crtc_call(const char* call) const {
    return fmt::format("{}({}, CRTC {}, {} at {})", call, device, crtc_id, connector, mode.name);
  }
};

// Frees in the reverse order of open(); every step checks what open() got to, so this also
// cleans up after an open() that failed half way.
KmsOutput::State::~State() {
  if (flip_pending) {
    if (auto s = wait_for_flip(); !s) logger().warn("{}", s.error().message);
  }
  if (mode_set && saved_crtc != nullptr) {
    const int ret = saved_crtc->mode_valid && saved_crtc->buffer_id != 0
                        ? drmModeSetCrtc(fd, saved_crtc->crtc_id, saved_crtc->buffer_id, saved_crtc->x, saved_crtc->y,
                                         &connector_id, 1, &saved_crtc->mode)
                        : drmModeSetCrtc(fd, saved_crtc->crtc_id, 0, 0, 0, nullptr, 0, nullptr);  // it was off
    if (ret != 0) logger().warn("{}", drm_failure(crtc_call("drmModeSetCrtc") + ", putting back what it showed before,", ret).message);
  }
  if (surface != nullptr) {
    if (pending != nullptr) gbm_surface_release_buffer(surface, pending);
    if (shown != nullptr) gbm_surface_release_buffer(surface, shown);
  }
  if (display != EGL_NO_DISPLAY) {
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (egl_surface != EGL_NO_SURFACE) eglDestroySurface(display, egl_surface);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    // This display belongs to our GBM device (unlike the surfaceless one): end it before it.
    eglTerminate(display);
  }
  if (surface != nullptr) gbm_surface_destroy(surface);  // removes the framebuffers (fd still open)
  if (gbm != nullptr) gbm_device_destroy(gbm);
  if (saved_crtc != nullptr) drmModeFreeCrtc(saved_crtc);
  if (fd >= 0) ::close(fd);
}

Status KmsOutput::State::wait_for_flip() {
  drmEventContext events{};
  events.version = 2;
  events.page_flip_handler = [](int, unsigned, unsigned, unsigned, void* user_data) {
    static_cast<State*>(user_data)->flip_pending = false;
  };
  const auto deadline = std::chrono::steady_clock::now() + kFlipTimeout;
  while (flip_pending) {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      return make_error(fmt::format("render: {}: no flip event within {} ms (is the display still attached?)",
                                    crtc_call("drmModePageFlip"), kFlipTimeout.count()));
    }
    pollfd p{fd, POLLIN, 0};
    const int n = ::poll(&p, 1, static_cast<int>(left));
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno_failure(fmt::format("poll({})", device));
    }
    if (n == 0) continue;  // the deadline check above ends it
    if ((p.revents & POLLIN) == 0) {
      return make_error(fmt::format("render: poll({}) failed: the device reported an error (revents 0x{:x})", device, p.revents));
    }
    if (drmHandleEvent(fd, &events) != 0) return errno_failure(fmt::format("drmHandleEvent({})", device));
  }
  // The flipped-to buffer is on screen: the one before it can be drawn into again.
  if (shown != nullptr) gbm_surface_release_buffer(surface, shown);
  shown = pending;
  pending = nullptr;
  return {};
}

Result<uint32_t> KmsOutput::State::framebuffer_for(gbm_bo* bo) {
  if (auto* fb = static_cast<Framebuffer*>(gbm_bo_get_user_data(bo)); fb != nullptr) return fb->id;
  const uint32_t width = gbm_bo_get_width(bo), height = gbm_bo_get_height(bo), format = gbm_bo_get_format(bo);
  const int planes = gbm_bo_get_plane_count(bo);
  if (planes < 1 || planes > 4) {
    return make_error(fmt::format("render: gbm_bo_get_plane_count({}) gave {} planes", device, planes));
  }
  uint32_t handles[4] = {}, strides[4] = {}, offsets[4] = {};
  for (int i = 0; i < planes; ++i) {
    const gbm_bo_handle handle = gbm_bo_get_handle_for_plane(bo, i);
    if (handle.s32 == -1) return make_error(fmt::format("render: gbm_bo_get_handle_for_plane({}, plane {}) failed", device, i));
    handles[i] = handle.u32;
    strides[i] = gbm_bo_get_stride_for_plane(bo, i);
    offsets[i] = gbm_bo_get_offset(bo, i);
  }
  uint32_t id = 0;
  const int ret = drmModeAddFB2(fd, width, height, format, handles, strides, offsets, &id, 0);
  if (ret != 0) {
    const std::string call = fmt::format("drmModeAddFB2({}, {}x{}, format 0x{:08x}, {} planes)", device, width, height, format, planes);
    if (format != GBM_FORMAT_XRGB8888 || planes != 1) return drm_failure(call, ret);
    // Drivers without drmModeAddFB2: the legacy call, which knows XRGB8888 as depth 24 at 32
    // bits per pixel.
    const std::string add_fb2 = std::strerror(ret < 0 ? -ret : errno);
    if (const int legacy = drmModeAddFB(fd, width, height, 24, 32, strides[0], handles[0], &id); legacy != 0) {
      return make_error(fmt::format("render: {} failed: {}; drmModeAddFB failed too: {}", call, add_fb2,
                                    std::strerror(legacy < 0 ? -legacy : errno)));
    }
  }
  // GBM owns the buffer and calls destroy_framebuffer when it frees it.
  gbm_bo_set_user_data(bo, new Framebuffer{fd, id}, destroy_framebuffer);
  return id;
}

KmsOutput::KmsOutput(std::unique_ptr<State> state) : state_(std::move(state)) {}
KmsOutput::~KmsOutput() = default;

const std::string& KmsOutput::device() const { return state_->device; }
const std::string& KmsOutput::connector() const { return state_->connector; }
const DisplayMode& KmsOutput::mode() const { return state_->mode; }
const std::string& KmsOutput::mode_reason() const { return state_->mode_reason; }

Result<std::unique_ptr<KmsOutput>> KmsOutput::open(const KmsOutputOptions& options) {
  auto s = std::make_unique<State>();
  s->device = options.device;
  const std::string& dev = s->device;

  // The device, its connectors, and the mode.
  s->fd = ::open(dev.c_str(), O_RDWR | O_CLOEXEC);
  if (s->fd < 0) return errno_failure(fmt::format("open({})", dev));
  DrmPtr<drmModeRes> resources(drmModeGetResources(s->fd));
  if (!resources) return errno_failure(fmt::format("drmModeGetResources({})", dev), "is it a KMS device, not a render node?");
  std::vector<DrmPtr<drmModeConnector>> connectors;
  std::vector<ConnectorState> states;
  for (int i = 0; i < resources->count_connectors; ++i) {
    DrmPtr<drmModeConnector> c(drmModeGetConnector(s->fd, resources->connectors[i]));
    if (!c) return errno_failure(fmt::format("drmModeGetConnector({}, connector {})", dev, resources->connectors[i]));
    states.push_back({connector_name(c->connector_type, c->connector_type_id), c->connection == DRM_MODE_CONNECTED});
    connectors.push_back(std::move(c));
  }
  auto index = choose_connector(states, options.connector);
  if (!index) return make_error(fmt::format("render: {}: {}", dev, index.error().message));
  const drmModeConnector& connector = *connectors[*index];
  s->connector = states[*index].name;
  s->connector_id = connector.connector_id;

  std::vector<DisplayMode> offered;
  for (int i = 0; i < connector.count_modes; ++i) offered.push_back(display_mode_from(connector.modes[i]));
  const auto choice = choose_mode(offered, options.requested, options.requested_hz);
  if (!choice) return make_error(fmt::format("render: {}: connector {} offers no modes", dev, s->connector));
  s->mode_info = connector.modes[choice->index];
  s->mode = offered[choice->index];
  s->mode_reason = choice->reason;
  logger().info("{}: {} at {}x{}, {:.2f} Hz ({})", dev, s->connector, s->mode.width, s->mode.height, s->mode.refresh_hz,
                s->mode_reason);

  // A CRTC: the one the connector's encoder drives now, else the first its encoders can.
  if (connector.encoder_id != 0) {
    DrmPtr<drmModeEncoder> encoder(drmModeGetEncoder(s->fd, connector.encoder_id));
    if (!encoder) return errno_failure(fmt::format("drmModeGetEncoder({}, encoder {})", dev, connector.encoder_id));
    s->crtc_id = encoder->crtc_id;
  }
  for (int e = 0; e < connector.count_encoders && s->crtc_id == 0; ++e) {
    DrmPtr<drmModeEncoder> encoder(drmModeGetEncoder(s->fd, connector.encoders[e]));
    if (!encoder) return errno_failure(fmt::format("drmModeGetEncoder({}, encoder {})", dev, connector.encoders[e]));
    for (int k = 0; k < resources->count_crtcs && k < 32; ++k) {
      if ((encoder->possible_crtcs & (1u << k)) != 0) {
        s->crtc_id = resources->crtcs[k];
        break;
      }
    }
  }
  if (s->crtc_id == 0) return make_error(fmt::format("render: {}: no CRTC can drive connector {}", dev, s->connector));
  s->saved_crtc = drmModeGetCrtc(s->fd, s->crtc_id);
  if (s->saved_crtc == nullptr) return errno_failure(fmt::format("drmModeGetCrtc({}, CRTC {})", dev, s->crtc_id));

  // GBM buffers the display can scan out and the GPU can render into.
  s->gbm = gbm_create_device(s->fd);
  if (s->gbm == nullptr) return make_error(fmt::format("render: gbm_create_device({}) failed", dev));
  s->surface = gbm_surface_create(s->gbm, static_cast<uint32_t>(s->mode.width), static_cast<uint32_t>(s->mode.height),
                                  GBM_FORMAT_XRGB8888, GBM_BO_USE_SCANOUT | GBM_BO_USE_RENDERING);
  if (s->surface == nullptr) {
    return make_error(fmt::format("render: gbm_surface_create({}, {}x{}, XRGB8888, scanout and rendering) failed", dev,
                                  s->mode.width, s->mode.height));
  }

  // EGL on that GBM device.
  const char* client_extensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (client_extensions == nullptr || (std::strstr(client_extensions, "EGL_KHR_platform_gbm") == nullptr &&
                                       std::strstr(client_extensions, "EGL_MESA_platform_gbm") == nullptr)) {
    return make_error("render: eglQueryString(EGL_EXTENSIONS): EGL has no GBM platform (EGL_KHR_platform_gbm)");
  }
  // Extension functions: looked up, not linked.
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  auto create_window_surface =
      reinterpret_cast<PFNEGLCREATEPLATFORMWINDOWSURFACEEXTPROC>(eglGetProcAddress("eglCreatePlatformWindowSurfaceEXT"));
  if (get_platform_display == nullptr || create_window_surface == nullptr) {
    return make_error("render: eglGetProcAddress(eglGetPlatformDisplayEXT, eglCreatePlatformWindowSurfaceEXT) found nothing (EGL too old)");
  }
  s->display = get_platform_display(EGL_PLATFORM_GBM_KHR, s->gbm, nullptr);
  if (s->display == EGL_NO_DISPLAY) return egl_failure(fmt::format("eglGetPlatformDisplayEXT(EGL_PLATFORM_GBM_KHR, {})", dev));
  EGLint major = 0, minor = 0;
  if (!eglInitialize(s->display, &major, &minor)) return egl_failure(fmt::format("eglInitialize({})", dev));
  if (!eglBindAPI(EGL_OPENGL_ES_API)) return egl_failure(fmt::format("eglBindAPI({}, EGL_OPENGL_ES_API)", dev));

  // A config whose native visual is the surface's format (kmscube's match_config_to_visual).
  const EGLint config_attributes[] = {EGL_SURFACE_TYPE, EGL_WINDOW_BIT, EGL_RED_SIZE,        8, EGL_GREEN_SIZE,      8,
                                      EGL_BLUE_SIZE,    8,              EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
  EGLint count = 0;
  if (!eglChooseConfig(s->display, config_attributes, nullptr, 0, &count)) {
    return egl_failure(fmt::format("eglChooseConfig({})", dev));
  }
  std::vector<EGLConfig> configs(static_cast<size_t>(count));
  if (count > 0 && !eglChooseConfig(s->display, config_attributes, configs.data(), count, &count)) {
    return egl_failure(fmt::format("eglChooseConfig({})", dev));
  }
  configs.resize(static_cast<size_t>(count));
  EGLConfig config = nullptr;
  for (EGLConfig c : configs) {
    EGLint visual = 0;
    if (!eglGetConfigAttrib(s->display, c, EGL_NATIVE_VISUAL_ID, &visual)) {
      return egl_failure(fmt::format("eglGetConfigAttrib({}, EGL_NATIVE_VISUAL_ID)", dev));
    }
    if (static_cast<uint32_t>(visual) == GBM_FORMAT_XRGB8888) {
      config = c;
      break;
    }
  }
  if (config == nullptr) {
    return make_error(fmt::format("render: eglChooseConfig({}): none of the {} OpenGL ES 3 window configs has the native visual XRGB8888",
                                  dev, configs.size()));
  }
  const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0, EGL_NONE};
  s->context = eglCreateContext(s->display, config, EGL_NO_CONTEXT, context_attributes);
  if (s->context == EGL_NO_CONTEXT) return egl_failure(fmt::format("eglCreateContext({}, OpenGL ES 3.0)", dev));
  s->egl_surface = create_window_surface(s->display, config, s->surface, nullptr);
  if (s->egl_surface == EGL_NO_SURFACE) return egl_failure(fmt::format("eglCreatePlatformWindowSurfaceEXT({})", dev));
  if (!eglMakeCurrent(s->display, s->egl_surface, s->egl_surface, s->context)) {
    return egl_failure(fmt::format("eglMakeCurrent({})", dev));
  }
  const auto* gl_renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  logger().info("{}: EGL {}.{} on GBM, GL_RENDERER {}", dev, major, minor, gl_renderer != nullptr ? gl_renderer : "(none)");
  return std::unique_ptr<KmsOutput>(new KmsOutput(std::move(s)));
}

Status KmsOutput::present() {
  State& s = *state_;
  // A flip that timed out last time: it may still happen, and its buffer may be on screen.
  if (s.flip_pending) {
    if (auto st = s.wait_for_flip(); !st) return st;
  }
  if (!eglSwapBuffers(s.display, s.egl_surface)) return egl_failure(fmt::format("eglSwapBuffers({})", s.device));
  gbm_bo* bo = gbm_surface_lock_front_buffer(s.surface);
  if (bo == nullptr) return make_error(fmt::format("render: gbm_surface_lock_front_buffer({}) failed", s.device));
  auto fb = s.framebuffer_for(bo);
  if (!fb) {
    gbm_surface_release_buffer(s.surface, bo);
    return fb.error();
  }
  if (!s.mode_set) {
    // The first frame sets the mode and shows the buffer at once.
    const int ret = drmModeSetCrtc(s.fd, s.crtc_id, *fb, 0, 0, &s.connector_id, 1, &s.mode_info);
    if (ret != 0) {
      gbm_surface_release_buffer(s.surface, bo);
      return drm_failure(s.crtc_call("drmModeSetCrtc"), ret);
    }
    s.mode_set = true;
    s.shown = bo;
    return {};
  }
  const int ret = drmModePageFlip(s.fd, s.crtc_id, *fb, DRM_MODE_PAGE_FLIP_EVENT, &s);
  if (ret != 0) {
    gbm_surface_release_buffer(s.surface, bo);
    return drm_failure(s.crtc_call("drmModePageFlip"), ret);
  }
  s.pending = bo;
  s.flip_pending = true;
  return s.wait_for_flip();
}

PresentStep present_by_kms(KmsOutput& output) {
  return [&output](ProjectorRenderer& renderer, const FrameInfo&) -> Status {
    if (renderer.size() != output.size()) {
      return make_error(fmt::format("render: the projector's frames are {}x{} but {} on {} shows {}x{} ({})",
                                    renderer.size().width, renderer.size().height, output.connector(), output.device(),
                                    output.size().width, output.size().height, output.mode_reason()));
    }
    if (auto s = renderer.blit_to_default_framebuffer(); !s) return s;
    return output.present();
  };
}

}  // namespace touchshell::render
