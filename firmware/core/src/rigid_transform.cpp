#include "touchshell/core/rigid_transform.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace touchshell {

Eigen::Matrix<double, 3, 4> Rigid3d::matrix() const {
  Eigen::Matrix<double, 3, 4> m;
  m.leftCols<3>() = rotation_matrix();
  m.col(3) = translation;
  return m;
}

double rotation_difference_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  // |w| of the relative quaternion is cos(angle / 2); the abs folds q and -q together.
  const double w = std::abs((a.conjugate() * b).normalized().w());
  return 2.0 * std::acos(std::min(1.0, w)) * 180.0 / std::numbers::pi;
}

Rigid3d camera_from_world_look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                  const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  // With y (image down) along -up, x = y × z = z × up.
  Eigen::Vector3d x = z.cross(up);
  assert(x.norm() > 1e-9 && "look_at: up is parallel to the view direction");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d world_from_camera_rotation;
  world_from_camera_rotation << x, y, z;  // columns: the camera axes in the world
  const Eigen::Matrix3d r = world_from_camera_rotation.transpose();
  return {r, -(r * eye)};
}

}  // namespace touchshell
