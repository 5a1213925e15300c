#include "touchshell/eval/calibration_eval.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "touchshell/calib/lut_builder.h"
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
  // Where the projector ray through a PRO2 point meets the shell.
  auto on_shell = [&](double u, double v) -> std::optional<Eigen::Vector3d> {
    auto ray = projector.model.unproject({u, v});
    if (!ray) return std::nullopt;
    const Eigen::Vector3d dir = rig_from_projector.rotation * *ray;
    const RayHit hit = shell->cast(Ray{rig_from_projector.translation.cast<float>(), dir.cast<float>()});
    if (!hit.hit) return std::nullopt;
    return Eigen::Vector3d(rig_from_projector.translation + hit.distance * dir);
  };
  constexpr int kRimSamples = 12;
  // A depth step this large between the centre and the rim is an edge of the shell: the disk
  // does not land on one piece of it.
  constexpr double kMaxRimStepMm = 10;
  for (const auto& circle : grid.circles()) {
    const auto centre = on_shell(circle.centre.x, circle.centre.y);
    if (!centre) continue;
    std::vector<Eigen::Vector3d> rim;
    for (int k = 0; k < kRimSamples; ++k) {
      const double a = 2 * M_PI * k / kRimSamples, r = grid.options().radius_px;
      auto p = on_shell(circle.centre.x + r * std::cos(a), circle.centre.y + r * std::sin(a));
      if (p && (*p - *centre).norm() < kMaxRimStepMm) rim.push_back(*p);
    }
    const bool disk_on_shell = static_cast<int>(rim.size()) == kRimSamples;
    int centre_seen = 0, disk_seen = 0;
    for (const auto& c : truth.cameras()) {
      if (!sees(c, *centre)) continue;
      ++centre_seen;
      if (disk_on_shell && std::all_of(rim.begin(), rim.end(), [&](const Eigen::Vector3d& p) { return sees(c, p); })) {
        ++disk_seen;
      }
    }
    auto found = points.find(circle.id);
    if (found != points.end()) {
      // A wrong ID puts the point where another circle is: the true projector sees it more
      // than half a pitch from the circle it was named for.
      auto seen_at = projector.model.project(projector.projector_from_rig * (rig_from_gfx3 * found->second));
      if (!seen_at || (*seen_at - Eigen::Vector2d(circle.centre.x, circle.centre.y)).norm() > grid.options().pitch_px / 2) {
        ++out.wrong_ids;
      }
    }
    if (centre_seen >= 2) {
      ++out.centre_seen_by_2;
      if (found != points.end()) ++out.centre_seen_by_2_reliable;
    }
    if (disk_seen >= 2) {
      ++out.circles_on_shell_seen_by_2;
      if (found != points.end()) ++out.circles_reliable_of_those;
    }
  }
  // Each dense vertex's distance to the nearest point of the true shell. Searched within
  // kFarMm: a vertex further than that counts as kFarMm, so that it is not dropped.
  constexpr float kFarMm = 50;
  std::vector<double> distances;
  for (const auto& v : surface.positions) {
    const Eigen::Vector3d p = rig_from_gfx3 * v.cast<double>();
    const ClosestPoint nearest = shell->closest_point(p.cast<float>(), kFarMm);
    distances.push_back(nearest.found ? nearest.distance : kFarMm);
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

namespace {

double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

}  // namespace

ProjectorError projector_errors(const CameraModel& model, const Rigid3d& projector_from_gfx3, const sim::Truth& truth) {
  const auto& t = truth.projector();
  const Rigid3d true_projector_from_gfx3 = t.projector_from_rig * truth.gfx3_from_rig().inverse();
  const auto& k = model.intrinsics();
  const auto& kt = t.model.intrinsics();
  ProjectorError e;
  e.focal_error_pct = 100 * std::max(std::abs(k.fx - kt.fx) / kt.fx, std::abs(k.fy - kt.fy) / kt.fy);
  e.principal_point_error_px = std::hypot(k.cx - kt.cx, k.cy - kt.cy);
  e.position_error_mm = (projector_from_gfx3.inverse().translation - true_projector_from_gfx3.inverse().translation).norm();
  e.rotation_error_deg = rotation_difference_deg(projector_from_gfx3.rotation, true_projector_from_gfx3.rotation);
  return e;
}

LutError lut_errors(const LookupTable& lut, const sim::Truth& truth) {
  LutError out;
  auto shell = RayCaster::create(truth.surface_rig());
  if (!shell) return out;
  const Rigid3d rig_from_gfx3 = truth.gfx3_from_rig().inverse();
  const auto& projector = truth.projector();
  std::vector<double> pixel_errors;
  for (int c = 0; c < lut.camera_count() && c < static_cast<int>(truth.cameras().size()); ++c) {
    const sim::CameraTruth& cam = truth.cameras()[static_cast<size_t>(c)];
    const Rigid3d rig_from_camera = cam.camera_from_rig.inverse();
    const ImageSize size = lut.camera_size(c);
    std::vector<Ray> rays;
    std::vector<Eigen::Vector2f> table_pro2;
    for (int y = 0; y < size.height; ++y) {
      for (int x = 0; x < size.width; ++x) {
        auto sample = lut.camera(c, x, y);
        if (!sample) continue;
        auto ray = cam.model.unproject({x, y});
        if (!ray) continue;
        rays.push_back(Ray{rig_from_camera.translation.cast<float>(), (rig_from_camera.rotation * *ray).cast<float>()});
        table_pro2.push_back(sample->pro2);
      }
    }
    std::vector<RayHit> hits(rays.size());
    shell->cast(rays, hits, {.threads = 0});
    for (size_t i = 0; i < rays.size(); ++i) {
      if (!hits[i].hit) continue;  // the table covers a pixel that sees past the true shell
      const Eigen::Vector3d p = (rays[i].origin + hits[i].distance * rays[i].direction).cast<double>();
      auto pro = projector.model.project(projector.projector_from_rig * p);
      if (!pro) continue;
      pixel_errors.push_back((*pro - table_pro2[i].cast<double>()).norm());
    }
  }
  out.cam_to_pro_samples = pixel_errors.size();
  out.cam_to_pro_median_px = quantile(pixel_errors, 0.5);
  out.cam_to_pro_p95_px = quantile(pixel_errors, 0.95);
  std::vector<double> distances;
  const ImageSize pro = lut.projector_size();
  for (int y = 0; y < pro.height; y += 2) {
    for (int x = 0; x < pro.width; x += 2) {
      auto sample = lut.projector(x, y);
      if (!sample) continue;
      const Eigen::Vector3d p = rig_from_gfx3 * sample->gfx3.cast<double>();
      const ClosestPoint nearest = shell->closest_point(p.cast<float>(), 50.0f);
      distances.push_back(nearest.found ? nearest.distance : 50.0);
    }
  }
  out.pro_to_gfx_samples = distances.size();
  if (!distances.empty()) {
    out.pro_to_gfx_mean_mm = std::accumulate(distances.begin(), distances.end(), 0.0) / static_cast<double>(distances.size());
    out.pro_to_gfx_p95_mm = quantile(distances, 0.95);
  }
  return out;
}

Result<LookupTable> true_lookup_table(const sim::Truth& truth, const std::string& board_id) {
  const Rigid3d rig_from_gfx3 = truth.gfx3_from_rig().inverse();
  const TriangleMesh shell_gfx3 = transformed(truth.surface_rig(), 1.0, truth.gfx3_from_rig());
  calib::LutInput input;
  for (const auto& c : truth.cameras()) input.cameras.push_back({c.name, c.model, c.camera_from_rig * rig_from_gfx3});
  input.projector = {"projector", truth.projector().model, truth.projector().projector_from_rig * rig_from_gfx3};
  input.surface = &shell_gfx3;
  input.board_id = board_id;
  input.calibration_id = "truth";
  return calib::build_lookup_table(input, {});
}

}  // namespace touchshell::eval
