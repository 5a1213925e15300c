#include "touchshell/calib/scan.h"

#include <opencv2/imgproc.hpp>

#include "touchshell/core/log.h"
#include "touchshell/core/ray_caster.h"

namespace touchshell::calib {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("calib");
  return l;
}

}  // namespace

Result<ScanResult> reconstruct_surface(const CircleGrid& grid, const std::vector<CameraDecoding>& decodings,
                                       const std::vector<CameraFileEntry>& cameras,
                                       const TriangulationOptions& triangulation, const SurfaceOptions& surface_options) {
  if (decodings.size() != cameras.size()) return make_error("scan: one decoding per camera is needed");
  ScanResult out;
  out.circles_projected = static_cast<int>(grid.circles().size());
  std::map<int, std::vector<PointView>> views;
  for (size_t c = 0; c < decodings.size(); ++c) {
    out.circles_detected.push_back(static_cast<int>(decodings[c].circles.size()));
    for (const auto& circle : decodings[c].circles) views[circle.id].push_back({c, circle.pixel});
  }
  std::vector<CameraModel> models;
  std::vector<Rigid3d> poses;
  for (const auto& c : cameras) {
    models.push_back(c.model);
    poses.push_back(c.camera_from_gfx3);
  }
  std::map<int, TriangulatedPoint> triangulated;
  for (auto& [id, v] : views) {
    if (v.size() < 2) continue;
    if (auto p = triangulate(models, poses, v, triangulation)) {
      triangulated.emplace(id, *p);
      out.points[id] = p->gfx3;
    }
  }
  out.circles_triangulated = static_cast<int>(triangulated.size());
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : poses) centre += p.inverse().translation;
  centre /= static_cast<double>(poses.size());
  auto surface = build_surface(grid, out.points, centre, surface_options);
  if (!surface) return surface.error();
  out.surface = std::move(*surface);
  out.circles_reliable = static_cast<int>(out.surface.reliable_ids.size());
  double sum2 = 0;
  for (int id : out.surface.reliable_ids) sum2 += std::pow(triangulated.at(id).rms_px, 2);
  out.triangulation_rms_px = out.circles_reliable > 0 ? std::sqrt(sum2 / out.circles_reliable) : 0;
  // Only the reliable points remain: the rest were stray or inconsistent.
  for (auto it = out.points.begin(); it != out.points.end();) {
    it = out.surface.reliable_ids.count(it->first) ? std::next(it) : out.points.erase(it);
  }
  logger().info("scan: {} circles projected, {} triangulated, {} reliable, RMS {:.3f} px; surface {} vertices",
                out.circles_projected, out.circles_triangulated, out.circles_reliable, out.triangulation_rms_px,
                out.surface.mesh.positions.size());
  return out;
}

cv::Mat decoded_circles_picture(const cv::Mat& capture, const CameraDecoding& decoding, const std::set<int>& reliable) {
  cv::Mat picture;
  cv::cvtColor(capture, picture, cv::COLOR_GRAY2BGR);
  for (const auto& c : decoding.circles) {
    const cv::Scalar colour = reliable.count(c.id) ? cv::Scalar(80, 220, 80) : cv::Scalar(0, 200, 255);
    cv::circle(picture, cv::Point(static_cast<int>(std::lround(c.pixel.x * 4)), static_cast<int>(std::lround(c.pixel.y * 4))),
               8, colour, 1, cv::LINE_AA, 2);
  }
  return picture;
}

cv::Mat surface_picture(const TriangleMesh& surface_gfx3, const CameraFileEntry& camera) {
  const ImageSize size = camera.model.size();
  cv::Mat picture(size.height, size.width, CV_8UC1, cv::Scalar(0));
  auto caster = RayCaster::create(surface_gfx3);
  if (!caster) return picture;
  const Rigid3d gfx3_from_camera = camera.camera_from_gfx3.inverse();
  const Eigen::Vector3f light = Eigen::Vector3f(0.3f, -0.5f, 1.0f).normalized();  // from behind the camera
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      auto ray = camera.model.unproject({x, y});
      if (!ray) continue;
      const Eigen::Vector3f dir = (gfx3_from_camera.rotation * *ray).cast<float>();
      const RayHit hit = caster->cast(Ray{gfx3_from_camera.translation.cast<float>(), dir});
      if (!hit.hit) continue;
      const float shade = 0.15f + 0.85f * std::abs(hit.normal.dot((gfx3_from_camera.rotation.cast<float>() * light)));
      picture.at<uint8_t>(y, x) = static_cast<uint8_t>(std::clamp(shade * 255.0f, 0.0f, 255.0f));
    }
  }
  return picture;
}

}  // namespace touchshell::calib
