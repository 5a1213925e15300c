#pragma once
// Projector calibration from the scan's correspondences: each reliable circle's PRO2 centre
// and its triangulated GFX3 point. The projector is an inverse camera, so the result is a
// CameraModel and a pose like a camera's. Pure.
//
// Steps: a normalised DLT for the 3 x 4 matrix P; its RQ decomposition into K, R and t;
// then Levenberg-Marquardt on the reprojection error (OpenCV's calibrateCamera over one
// non-planar view, K as the guess), with or without radial distortion, dropping points that
// reproject far from the rest.

#include <Eigen/Core>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"
#include "touchshell/core/rigid_transform.h"

namespace touchshell::calib {

struct ProjectorCorrespondence {
  Eigen::Vector2d pro2;  // the projector pixel
  Eigen::Vector3d gfx3;  // where it lands on the shell
};

struct ProjectorCalibrationOptions {
  // Radial distortion k1 refined; false keeps a pure pinhole. Projector lenses distort
  // little, but a little is a pixel at the edge of a 1920 px image. k2 stays 0: from the one
  // view a projector gives, k1 and k2 trade against each other and the focal length, and the
  // solver's answer along that valley changed between amd64 and arm64.
  bool radial_distortion = true;
  // After a first refinement, points reprojecting more than this many times the median
  // error (and more than 1 px) are dropped and the model refined again.
  double outlier_factor = 5;
  int min_points = 50;
  // The points must span at least this fraction of their distance from the projector in
  // depth: a flat set cannot separate the focal length from the distance.
  double min_depth_spread = 0.02;
  Status check() const;
};

struct ProjectorCalibration {
  CameraModel model;
  Rigid3d projector_from_gfx3;
  double rms_px = 0;        // over the points kept
  double dlt_rms_px = 0;    // of the linear estimate, before refinement
  int points = 0, points_used = 0;
};

// The normalised DLT alone: P with x_pro ~ P [X; 1]. Empty when the system is degenerate.
std::optional<Eigen::Matrix<double, 3, 4>> projection_matrix_dlt(const std::vector<ProjectorCorrespondence>& points);

// P = K [R | t] with K upper triangular, positive focal lengths and det R = +1.
struct ProjectionDecomposition {
  Eigen::Matrix3d K;
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};
ProjectionDecomposition decompose_projection(const Eigen::Matrix<double, 3, 4>& P);

Result<ProjectorCalibration> calibrate_projector(const std::vector<ProjectorCorrespondence>& points,
                                                 ImageSize projector, const ProjectorCalibrationOptions& options);

}  // namespace touchshell::calib
