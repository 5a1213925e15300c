#pragma once
// The projector's output on the box, after kmscube: GLES3 on EGL on GBM on a DRM device. open()
// picks a connector, a mode (display_mode.h) and a CRTC, and makes a GBM scanout surface with
// an EGL window surface on it; present() swaps, wraps the front buffer in a framebuffer and
// page-flips to it at the next vblank, which paces the render loop by the display. Needs a
// real DRM device (/dev/dri/card*) with a display: here it was only built, not run; only its
// pure parts (names, modes, the connector choice) and open()'s errors are tested.
//
// The context is current on the thread that opened the output: open it, present and destroy
// it on the render thread; create the ProjectorRenderer after it and destroy it before.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"
#include "touchshell/render/display_mode.h"
#include "touchshell/render/render_loop.h"

// libdrm's mode type, declared here so that this header does not need libdrm's headers.
struct _drmModeModeInfo;
typedef struct _drmModeModeInfo drmModeModeInfo;  // as libdrm spells it, so the two agree

namespace touchshell::render {

// --- Pure parts, tested without hardware ---

// The kernel's name of a connector, as in /sys/class/drm and xrandr: its type as
// drmModeGetConnectorTypeName gives it, a dash, its index among connectors of that type
// ("HDMI-A-1", "DP-2", "eDP-1"). A type libdrm does not know gives "Unknown<type>-<index>".
std::string connector_name(uint32_t connector_type, uint32_t connector_type_id);

// A KMS mode as a DisplayMode. The refresh rate is computed as the kernel does
// (drm_mode_vrefresh) but not rounded: clock / (htotal * vtotal), doubled for interlaced
// modes (two fields a frame), halved for doublescan and divided by vscan above 1; 0 when a
// total is 0. Preferred is the driver's DRM_MODE_TYPE_PREFERRED.
DisplayMode display_mode_from(const drmModeModeInfo& mode);

struct ConnectorState {
  std::string name;  // connector_name()
  bool connected = false;
};

// The connector to drive: the one named `requested`, which must be connected, or when
// `requested` is empty the first connected one. The error names the requested connector and
// lists every connector with its state.
Result<size_t> choose_connector(const std::vector<ConnectorState>& connectors, const std::string& requested);

// --- The output ---

struct KmsOutputOptions {
  std::string device = "/dev/dri/card0";
  std::string connector;    // empty: the first connected
  ImageSize requested{};    // the projector's resolution
  double requested_hz = 60;
};

class KmsOutput {
 public:
  // Opens the device and sets everything up, with the context current on this thread. The
  // display changes only at the first present().
  static Result<std::unique_ptr<KmsOutput>> open(const KmsOutputOptions& options);
  // Puts back what the CRTC showed before, then frees everything in reverse order.
  ~KmsOutput();
  KmsOutput(const KmsOutput&) = delete;
  KmsOutput& operator=(const KmsOutput&) = delete;

  const std::string& device() const;
  const std::string& connector() const;  // e.g. "HDMI-A-1"
  const DisplayMode& mode() const;
  const std::string& mode_reason() const;  // ModeChoice::reason: why this mode
  ImageSize size() const { return {mode().width, mode().height}; }

  // Shows what was drawn on the window surface (the default framebuffer): swaps, sets the
  // mode on the first call, else flips at the next vblank and waits for it (at most 1 s,
  // then an error; the next call waits for that flip again before going on).
  Status present();

 private:
  struct State;
  explicit KmsOutput(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// The render loop's present step for a KMS output: blits the renderer's frame onto the
// output's window surface, then presents. The renderer must be the output's size (a
// projector calibrated at another resolution than the mode is an error, not a corner of the
// screen).
PresentStep present_by_kms(KmsOutput& output);

}  // namespace touchshell::render
