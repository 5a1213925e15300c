#pragma once
// The pinhole camera with OpenCV's distortion (k1 k2 p1 p2 k3), used for the IR cameras and,
// as an inverse camera, for the projector.
//
// Conventions (DESIGN.md §2): pixel (0, 0) is the centre of the top-left pixel, x to the
// right, y down; the camera looks along +z. "Normalized" coordinates are the undistorted
// image-plane coordinates (X/Z, Y/Z); "distorted normalized" coordinates are those after
// the lens model, before the intrinsic matrix. This matches cv::projectPoints.
//
// All functions are pure and thread-safe.

#include <Eigen/Core>
#include <limits>
#include <optional>

#include "touchshell/core/result.h"

namespace touchshell {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool operator==(const Distortion&) const = default;
};

struct PinholeIntrinsics {
  double fx = 0, fy = 0;  // focal lengths in pixels
  double cx = 0, cy = 0;  // principal point in pixels
  bool operator==(const PinholeIntrinsics&) const = default;
};

struct ImageSize {
  int width = 0, height = 0;
  bool operator==(const ImageSize&) const = default;
};

class CameraModel {
 public:
  CameraModel() = default;
  // Use create() for values from outside (files, users); this one asserts nothing.
  CameraModel(ImageSize size, PinholeIntrinsics intrinsics, Distortion distortion = {});

  // Checks the size, focal lengths and principal point; the error names the bad value.
  static Result<CameraModel> create(ImageSize size, PinholeIntrinsics intrinsics,
                                    Distortion distortion = {});

  ImageSize size() const { return size_; }
  const PinholeIntrinsics& intrinsics() const { return intrinsics_; }
  const Distortion& distortion() const { return distortion_; }
  Eigen::Matrix3d K() const;

  // Point in the camera frame -> pixel. Empty when the point is not in front of the camera
  // (z <= 0), or so far off-axis that the radial distortion is no longer monotonic there,
  // where a real lens could not image it but the polynomial would fold it back into view.
  // The pixel may lie outside the image: check with contains().
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& point_in_camera) const;

  // Pixel -> unit ray in the camera frame (z > 0). Empty when undistortion does not
  // converge, which only happens outside the lens's valid field.
  std::optional<Eigen::Vector3d> unproject(const Eigen::Vector2d& pixel) const;

  // Undistorted normalized -> pixel (applies the lens).
  Eigen::Vector2d pixel_from_normalized(const Eigen::Vector2d& normalized) const;
  // Pixel -> undistorted normalized (removes the lens, iteratively).
  std::optional<Eigen::Vector2d> normalized_from_pixel(const Eigen::Vector2d& pixel) const;

  // The lens alone, on normalized coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& normalized) const;
  std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d& distorted) const;

  // True when the pixel lies on the sensor: [-0.5, width - 0.5) x [-0.5, height - 0.5).
  bool contains(const Eigen::Vector2d& pixel) const;

  // Squared normalized radius up to which the radial distortion r*(1+k1 r^2+k2 r^4+k3 r^6)
  // grows with r; infinity when it always does.
  double max_radius_squared() const { return max_radius_squared_; }

  bool operator==(const CameraModel& other) const {
    return size_ == other.size_ && intrinsics_ == other.intrinsics_ &&
           distortion_ == other.distortion_;
  }

 private:
  ImageSize size_;
  PinholeIntrinsics intrinsics_;
  Distortion distortion_;
  double max_radius_squared_ = std::numeric_limits<double>::infinity();
};

// The OpenGL projection matrix that matches a pinhole's K (lens distortion aside) for a
// camera looking down -z with y up: clip = P * (x, -y, -z, 1) of a point in this camera's
// frame. Pixel (0, 0)'s centre maps to the centre of the top-left pixel of the viewport; an
// off-centre principal point becomes an off-axis frustum. near and far in the point's units.
Eigen::Matrix4d gl_projection(const CameraModel& model, double near, double far);

// The first s = r^2 > 0 where d/dr [r (1 + k1 s + k2 s^2 + k3 s^3)] = 1 + 3 k1 s + 5 k2 s^2
// + 7 k3 s^3 reaches zero; infinity if it never does. Pure; exposed for tests.
double max_monotonic_radius_squared(const Distortion& distortion);

}  // namespace touchshell
