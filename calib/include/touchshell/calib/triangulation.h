#pragma once
// Triangulating a point seen by several calibrated cameras: linear (DLT on undistorted
// rays), then Gauss-Newton on the reprojection error, then rejection by that error. Pure.

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/rigid_transform.h"

namespace touchshell::calib {

struct PointView {
  size_t camera = 0;
  cv::Point2d pixel;  // CAM2
};

struct TriangulationOptions {
  double max_reprojection_px = 1.0;  // every used view must reproject this close
  int iterations = 10;
};

struct TriangulatedPoint {
  Eigen::Vector3d gfx3;
  double rms_px = 0, max_px = 0;
  std::vector<size_t> cameras;  // the views used
};

// Empty when fewer than two views agree within the limit (the worst view is dropped while at
// least two remain), or the point lies behind a camera.
std::optional<TriangulatedPoint> triangulate(const std::vector<CameraModel>& models,
                                             const std::vector<Rigid3d>& camera_from_gfx3,
                                             std::vector<PointView> views, const TriangulationOptions& options);

}  // namespace touchshell::calib
