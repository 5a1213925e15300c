#include "touchshell/core/rigid_transform.h"

#include <gtest/gtest.h>

#include <random>

namespace touchshell {
namespace {

Rigid3d random_transform(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return {q.normalized(), Eigen::Vector3d(n(rng), n(rng), n(rng)) * 100.0};
}

// Tolerances: a chain of a few double-precision rotations of 100 mm vectors loses ~1e-13 mm.
constexpr double kTolMm = 1e-9;

TEST(Rigid3d, AppliesRotationThenTranslation) {
  const Rigid3d b_from_a(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())),
                         Eigen::Vector3d(10, 0, 0));
  const Eigen::Vector3d x_in_b = b_from_a * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR((x_in_b - Eigen::Vector3d(10, 1, 0)).norm(), 0, kTolMm);
}

TEST(Rigid3d, CompositionChainsFrames) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d cam1_from_cam0 = random_transform(rng);
    const Rigid3d cam2_from_cam1 = random_transform(rng);
    const Rigid3d cam2_from_cam0 = cam2_from_cam1 * cam1_from_cam0;
    const Eigen::Vector3d x_in_cam0(12, -7, 300);
    EXPECT_NEAR((cam2_from_cam0 * x_in_cam0 - cam2_from_cam1 * (cam1_from_cam0 * x_in_cam0)).norm(),
                0, kTolMm);
  }
}

TEST(Rigid3d, InverseUndoesAndComposesToIdentity) {
  std::mt19937 rng(5);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d b_from_a = random_transform(rng);
    const Rigid3d a_from_b = b_from_a.inverse();
    const Eigen::Vector3d x(1, 2, 3);
    EXPECT_NEAR((a_from_b * (b_from_a * x) - x).norm(), 0, kTolMm);
    const Rigid3d identity = a_from_b * b_from_a;
    EXPECT_NEAR(identity.translation.norm(), 0, kTolMm);
    EXPECT_NEAR(rotation_difference_deg(identity.rotation, Eigen::Quaterniond::Identity()), 0, 1e-6);
  }
}

TEST(Rigid3d, MatrixMatchesApply) {
  std::mt19937 rng(9);
  const Rigid3d t = random_transform(rng);
  const Eigen::Vector3d x(4, 5, 6);
  EXPECT_NEAR((t.matrix() * x.homogeneous() - t * x).norm(), 0, kTolMm);
}

TEST(Rigid3d, RotationDifferenceInDegrees) {
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.5 * M_PI / 180.0, Eigen::Vector3d::UnitX()));
  EXPECT_NEAR(rotation_difference_deg(a, b), 0.5, 1e-9);
  // q and -q are the same rotation.
  EXPECT_NEAR(rotation_difference_deg(b, Eigen::Quaterniond(-b.coeffs())), 0.0, 1e-6);
}

TEST(LookAt, CameraLooksAtTargetWithImageUpAlongUp) {
  const Eigen::Vector3d eye(-85, -95, -130), target(0, 0, 80), up(0, 1, 0);
  const Rigid3d camera_from_world = camera_from_world_look_at(eye, target, up);
  EXPECT_NEAR((camera_from_world * eye).norm(), 0, kTolMm);
  const Eigen::Vector3d t = camera_from_world * target;
  EXPECT_NEAR(t.x(), 0, kTolMm);
  EXPECT_NEAR(t.y(), 0, kTolMm);
  EXPECT_NEAR(t.z(), (target - eye).norm(), kTolMm);
  // A point above the target appears higher in the image: smaller y (y points down).
  EXPECT_LT((camera_from_world * (target + up)).y(), 0);
  EXPECT_NEAR(camera_from_world.rotation_matrix().determinant(), 1.0, 1e-12);
}

}  // namespace
}  // namespace touchshell
