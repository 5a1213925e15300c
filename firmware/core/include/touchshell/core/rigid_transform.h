#pragma once
// Rigid transforms named by frame (DESIGN.md §2).
//
// A transform is named `b_from_a` and maps a point in frame a to frame b:
// x_in_b = R * x_in_a + t. Composition reads right to left, so the frames cancel:
// cam2_from_cam0 = cam2_from_cam1 * cam1_from_cam0.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace touchshell {

struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& r, const Eigen::Vector3d& t)
      : rotation(r.normalized()), translation(t) {}
  Rigid3d(const Eigen::Matrix3d& r, const Eigen::Vector3d& t)
      : rotation(Eigen::Quaterniond(r).normalized()), translation(t) {}

  Eigen::Matrix3d rotation_matrix() const { return rotation.toRotationMatrix(); }
  // [R | t], 3x4.
  Eigen::Matrix<double, 3, 4> matrix() const;

  Eigen::Vector3d operator*(const Eigen::Vector3d& x_in_a) const {
    return rotation * x_in_a + translation;
  }
  // c_from_a = c_from_b * b_from_a
  Rigid3d operator*(const Rigid3d& b_from_a) const {
    return {rotation * b_from_a.rotation, rotation * b_from_a.translation + translation};
  }
  // a_from_b from b_from_a
  Rigid3d inverse() const {
    Eigen::Quaterniond r_inv = rotation.conjugate();
    return {r_inv, -(r_inv * translation)};
  }
};

// The angle of the rotation that takes a to b, in degrees, in [0, 180].
double rotation_difference_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

// camera_from_world for a camera at `eye` (world frame) looking at `target`, with the image's
// "up" (-y in the camera frame) as close to `up` as the view direction allows. The camera
// looks along its +z, x to the right, y down (OpenCV). `up` must not be parallel to the view.
Rigid3d camera_from_world_look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                  const Eigen::Vector3d& up);

}  // namespace touchshell
