#pragma once
// A sim shell as a calibration would see it, for the landmark and fit tests: in a frame of
// its own (GFX3 is the projector's world, not the rig's), with the face frame the projector
// gives. The sim rig's projector sits 40 mm below the face's axis, so its forward looks up
// through the face by 5.6 degrees.

#include <Eigen/Geometry>

#include "touchshell/core/mesh.h"
#include "touchshell/render/face_landmarks.h"

namespace touchshell::render {

struct PlacedShell {
  TriangleMesh mesh;
  FaceFrame frame;
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  Eigen::Vector3d to_scan(const Eigen::Vector3d& rig) const { return rotation * rig + translation; }
};

inline PlacedShell placed(const TriangleMesh& shell) {
  PlacedShell p;
  const Eigen::Matrix3d to_camera = (Eigen::Matrix3d() << -1, 0, 0, 0, -1, 0, 0, 0, 1).finished();
  p.rotation = Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix() * to_camera;
  p.translation = {15, -25, 420};
  p.mesh = transformed(shell, 1.0, Rigid3d(p.rotation, p.translation));
  p.frame.forward = p.rotation * Eigen::Vector3d(0, 40, 410).normalized();
  p.frame.up = p.rotation * Eigen::Vector3d::UnitY();
  return p;
}

}  // namespace touchshell::render
