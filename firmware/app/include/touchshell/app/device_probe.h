#pragma once
// What the daemon can open on a board, before any backend is started: for each device,
// whether its backend is in this build and whether its device node is there.

#include <functional>
#include <filesystem>
#include <string>
#include <vector>

#include "touchshell/core/board.h"

namespace touchshell::app {

enum class ProbeStatus {
  available,        // the backend is built and the device node exists
  missing,          // the backend is built, but the device is not there
  backend_not_built,// the board asks for a backend this build does not have
};
const char* to_string(ProbeStatus status);

struct DeviceProbe {
  std::string kind;     // camera, projector, gpio, audio
  std::string name;     // the device's name or role on the board
  std::string backend;  // as in the board file
  ProbeStatus status = ProbeStatus::missing;
  std::string detail;   // what was looked at, and what to do
};

// `exists` says whether a device node is present; the daemon passes the real filesystem,
// tests pass a fake one. Pure otherwise.
std::vector<DeviceProbe> probe_devices(
    const Board& board, const std::function<bool(const std::filesystem::path&)>& exists);

}  // namespace touchshell::app
