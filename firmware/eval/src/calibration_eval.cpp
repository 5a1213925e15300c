#include "touchshell/eval/calibration_eval.h"

#include <fmt/format.h>

#include <cmath>

namespace touchshell::eval {

Result<std::vector<CameraError>> camera_errors(const std::vector<calib::CameraFileEntry>& estimated,
                                               const sim::Truth& truth) {
  std::vector<CameraError> out;
  const Rigid3d rig_from_gfx3 = truth.gfx3_from_rig().inverse();
  for (const auto& e : estimated) {
    const sim::CameraTruth* t = nullptr;
    for (const auto& c : truth.cameras()) {
      if (c.name == e.name) t = &c;
    }
    if (t == nullptr) return make_error(fmt::format("camera {}: not on this board", e.name));
    const auto& k = e.model.intrinsics();
    const auto& kt = t->model.intrinsics();
    CameraError err{e.name, 0, 0, 0, 0};
    err.focal_error_pct = 100 * std::max(std::abs(k.fx - kt.fx) / kt.fx, std::abs(k.fy - kt.fy) / kt.fy);
    err.principal_point_error_px = std::hypot(k.cx - kt.cx, k.cy - kt.cy);
    const Rigid3d true_camera_from_gfx3 = t->camera_from_rig * rig_from_gfx3;
    err.rotation_error_deg = rotation_difference_deg(e.camera_from_gfx3.rotation, true_camera_from_gfx3.rotation);
    // Compare the camera centres in GFX3: what a wrong pose moves.
    const Eigen::Vector3d centre = e.camera_from_gfx3.inverse().translation;
    const Eigen::Vector3d true_centre = true_camera_from_gfx3.inverse().translation;
    err.translation_error_mm = (centre - true_centre).norm();
    out.push_back(err);
  }
  return out;
}

}  // namespace touchshell::eval
