#include "touchshell/app/device_probe.h"

#include <fmt/format.h>

#include "touchshell/core/build_info.h"

namespace touchshell::app {
namespace {

// The probe looks for what a device needs before it is opened (a device node, a recording);
// opening it (firmware/hw) then says what else is wrong.
constexpr const char* kSimulated = "simulated rig";

DeviceProbe probe_node(std::string kind, std::string name, std::string backend,
                       std::string_view build_name, const std::filesystem::path& node,
                       const std::function<bool(const std::filesystem::path&)>& exists) {
  DeviceProbe p{std::move(kind), std::move(name), std::move(backend), ProbeStatus::missing, ""};
  if (!backend_built(build_name)) {
    p.status = ProbeStatus::backend_not_built;
    p.detail = fmt::format("this build has no {} backend; install its library "
                           "(toolchain/setup-host.sh) and rebuild",
                           build_name);
  } else if (node.empty()) {
    p.detail = "no device given on the board";
  } else if (exists(node)) {
    p.status = ProbeStatus::available;
    p.detail = node.string();
  } else {
    p.detail = fmt::format("{} is not there; check the cable and the board file", node.string());
  }
  return p;
}

std::filesystem::path gpio_chip_node(const std::string& chip) {
  if (chip.empty() || chip.front() == '/') return chip;
  return std::filesystem::path("/dev") / chip;
}

}  // namespace

const char* to_string(ProbeStatus status) {
  switch (status) {
    case ProbeStatus::available: return "available";
    case ProbeStatus::missing: return "missing";
    case ProbeStatus::backend_not_built: return "backend not built";
  }
  return "?";
}

std::vector<DeviceProbe> probe_devices(
    const Board& board, const std::function<bool(const std::filesystem::path&)>& exists) {
  std::vector<DeviceProbe> probes;
  for (const auto& c : board.cameras) {
    switch (c.backend) {
      case CameraBackend::sim:
        probes.push_back({"camera", c.name, "sim", ProbeStatus::available, kSimulated});
        break;
      case CameraBackend::replay: {
        const std::filesystem::path index = std::filesystem::path(c.device) / "frames.csv";
        const bool there = !c.device.empty() && exists(index);
        probes.push_back({"camera", c.name, "replay", there ? ProbeStatus::available : ProbeStatus::missing,
                          there ? c.device : fmt::format("{} is not there (record one with `touchshell record`)", index.string())});
        break;
      }
      case CameraBackend::v4l2:
        probes.push_back(probe_node("camera", c.name, "v4l2", "v4l2", c.device, exists));
        break;
      case CameraBackend::libcamera:
        // libcamera names cameras by id or model, not by a device node: opening the camera
        // looks it up (and waits for it when it is not there).
        probes.push_back({"camera", c.name, "libcamera",
                          backend_built("libcamera") ? ProbeStatus::available : ProbeStatus::backend_not_built,
                          backend_built("libcamera")
                              ? fmt::format("'{}', looked up in libcamera when opened ('touchshell cameras list' shows what it has)", c.device)
                              : std::string("this build has no libcamera backend; install libcamera-dev (toolchain/setup-host.sh) and rebuild")});
        break;
    }
  }
  for (const auto& p : board.projectors) {
    switch (p.backend) {
      case ProjectorBackend::sim:
        probes.push_back({"projector", p.name, "sim", ProbeStatus::available, kSimulated});
        break;
      case ProjectorBackend::offscreen:
        probes.push_back({"projector", p.name, "offscreen", ProbeStatus::available, "no display: the picture is kept for the panel"});
        break;
      case ProjectorBackend::kms:
        probes.push_back(probe_node("projector", p.name, "kms", "kms", p.device, exists));
        break;
    }
  }
  for (const auto& g : board.gpio) {
    if (g.chip == "sim") {
      probes.push_back({"gpio", g.role, "sim", ProbeStatus::available, kSimulated});
    } else {
      probes.push_back(probe_node("gpio", g.role, "gpiod", "gpiod", gpio_chip_node(g.chip), exists));
    }
  }
  switch (board.audio.backend) {
    case AudioBackend::none:
      break;
    case AudioBackend::wav:
      probes.push_back({"audio", "speaker", "wav", ProbeStatus::available, "WAV files, one per utterance"});
      break;
    case AudioBackend::alsa:
      // An ALSA PCM is a name, not a node: whether it plays shows when it opens.
      probes.push_back({"audio", "speaker", "alsa", backend_built("alsa") ? ProbeStatus::available : ProbeStatus::backend_not_built,
                        backend_built("alsa") ? fmt::format("PCM '{}' (opened at start)", board.audio.device)
                                              : std::string("this build has no alsa backend; install its library (toolchain/setup-host.sh) and rebuild")});
      break;
  }
  return probes;
}

}  // namespace touchshell::app
