#include "touchshell/eval/calibration_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "touchshell/core/ray_caster.h"

namespace touchshell::eval {

ScanError scan_errors(const calib::CircleGrid& grid, const std::map<int, Eigen::Vector3d>& points,
                      const TriangleMesh& surface, const sim::Truth& truth) {
  ScanError out;
  auto shell = RayCaster::create(truth.surface_rig());
  if (!shell) return out;
  const auto& projector = truth.projector();
  const Rigid3d rig_from_projector = projector.projector_from_rig.inverse();
  const Rigid3d rig_from_gfx3 = truth.gfx3_from_rig().inverse();
  auto sees = [&](const sim::CameraTruth& c, const Eigen::Vector3d& p) {
    auto pixel = c.model.project(c.camera_from_rig * p);
    if (!pixel || !c.model.contains(*pixel)) return false;
    const Eigen::Vector3d centre = c.camera_from_rig.inverse().translation;
    const Eigen::Vector3d v = p - centre;
    const RayHit hit = shell->cast(Ray{centre.cast<float>(), v.normalized().cast<float>()});
    return hit.hit && hit.distance > v.norm() - 0.5;
  };
  for (const auto& circle : grid.circles()) {
    auto ray = projector.model.unproject({circle.centre.x, circle.centre.y});
    if (!ray) continue;
    const Eigen::Vector3d dir = rig_from_projector.rotation * *ray;
    const RayHit hit = shell->cast(Ray{rig_from_projector.translation.cast<float>(), dir.cast<float>()});
    if (!hit.hit) continue;
    const Eigen::Vector3d on_shell = rig_from_projector.translation + hit.distance * dir;
    int seen = 0;
    for (const auto& c : truth.cameras()) seen += sees(c, on_shell) ? 1 : 0;
    auto found = points.find(circle.id);
    if (found != points.end()) {
      // A wrong ID puts the point where another circle is: the true projector sees it more
      // than half a pitch from the circle it was named for.
      auto seen_at = projector.model.project(projector.projector_from_rig * (rig_from_gfx3 * found->second));
      if (!seen_at || (*seen_at - Eigen::Vector2d(circle.centre.x, circle.centre.y)).norm() > grid.options().pitch_px / 2) {
        ++out.wrong_ids;
      }
    }
    if (seen < 2) continue;
    ++out.circles_on_shell_seen_by_2;
    if (found != points.end()) ++out.circles_reliable_of_those;
  }
  // Each dense vertex's distance to the true shell, looked for along its normal both ways.
  std::vector<double> distances;
  for (size_t i = 0; i < surface.positions.size(); ++i) {
    const Eigen::Vector3d p = rig_from_gfx3 * surface.positions[i].cast<double>();
    const Eigen::Vector3d n = rig_from_gfx3.rotation * surface.normals[i].cast<double>();
    double best = 1e9;
    for (double sign : {1.0, -1.0}) {
      const RayHit hit = shell->cast(Ray{p.cast<float>(), (sign * n).cast<float>(), 0.0f, 20.0f});
      if (hit.hit) best = std::min(best, static_cast<double>(hit.distance));
    }
    if (best < 1e9) distances.push_back(best);
  }
  if (!distances.empty()) {
    out.surface_mean_mm = std::accumulate(distances.begin(), distances.end(), 0.0) / static_cast<double>(distances.size());
    std::sort(distances.begin(), distances.end());
    out.surface_p95_mm = distances[static_cast<size_t>(0.95 * static_cast<double>(distances.size() - 1))];
  }
  return out;
}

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
