#pragma once
// Choosing the projector's display mode on KMS (pure, so it is tested without hardware): the
// board's requested resolution and refresh rate if the connector offers it, else the mode
// the connector marks preferred, else the largest (then the fastest).

#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"

namespace touchshell::render {

struct DisplayMode {
  int width = 0, height = 0;
  double refresh_hz = 0;
  bool preferred = false;
  std::string name;  // as the driver gives it, e.g. "1920x1080"
};

struct ModeChoice {
  size_t index = 0;     // into the offered modes
  std::string reason;   // "requested", "preferred (1280x720 at 60 Hz was not offered)", ...
};

// Empty when no mode is offered. A requested refresh rate matches within 0.5 Hz (drivers
// report 59.94 for 60).
std::optional<ModeChoice> choose_mode(const std::vector<DisplayMode>& offered, ImageSize requested, double requested_hz);

}  // namespace touchshell::render
