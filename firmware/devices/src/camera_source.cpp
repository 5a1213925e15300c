#include "touchshell/devices/camera_source.h"

#include <fmt/format.h>

#include "touchshell/core/log.h"

namespace touchshell {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("devices");
  return l;
}

}  // namespace

Result<CameraControls> CameraSource::set_controls(const CameraControls&) {
  return make_error(fmt::format("camera {}: this camera has no exposure or gain controls (a replayed recording plays what "
                                "was recorded); remove its controls from the board",
                                name()));
}

Status start_cameras(std::span<CameraSource* const> cameras) {
  for (CameraSource* camera : cameras) {
    if (auto status = camera->start(); !status) return status;
  }
  return {};
}

Status apply_camera_profiles(std::span<CameraSource* const> cameras, const std::vector<CameraConfig>& configs, CameraMode mode) {
  for (size_t i = 0; i < cameras.size() && i < configs.size(); ++i) {
    const auto& profile = configs[i].controls.of(mode);
    if (!profile) continue;
    auto set = cameras[i]->set_controls(*profile);
    if (!set) return make_error(fmt::format("{} profile: {}", to_string(mode), set.error().message));
    logger().info("camera {}: {} profile: exposure {:g} us (asked {:g}), gain {} (asked {})", cameras[i]->name(), to_string(mode),
                  set->exposure_us, profile->exposure_us, set->gain ? fmt::format("{:g}", *set->gain) : "as it was",
                  profile->gain ? fmt::format("{:g}", *profile->gain) : "nothing");
  }
  return {};
}

}  // namespace touchshell
