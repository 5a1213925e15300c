#include "touchshell/calib/projector_calibration.h"

#include <gtest/gtest.h>

#include <random>

namespace touchshell::calib {
namespace {

// A projector 330 mm behind a head-sized bump, like the sim rig's.
struct Scene {
  CameraModel model{{1920, 1080}, {2000, 1995, 962.5, 535.0}, {0.01, 0, 0, 0, 0}};
  Rigid3d projector_from_gfx3 = Rigid3d(Eigen::AngleAxisd(0.2, Eigen::Vector3d(0.3, 1, 0.1).normalized()).toRotationMatrix(),
                                        Eigen::Vector3d(40, -20, 360));
};

// Points on a dome in front of the projector, seen through the true model, with pixel noise.
std::vector<ProjectorCorrespondence> dome(const Scene& s, int count, double noise_px, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(80, 1840), v(60, 1020);
  std::normal_distribution<double> noise(0, noise_px);
  const Rigid3d gfx3_from_projector = s.projector_from_gfx3.inverse();
  std::vector<ProjectorCorrespondence> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::Vector2d pixel(u(rng), v(rng));
    const Eigen::Vector3d ray = *s.model.unproject(pixel);
    // Depth varies by 80 mm over the image, as a face does.
    const double depth = 330 + 80 * std::exp(-((pixel - Eigen::Vector2d(960, 540)).squaredNorm()) / (2 * 400.0 * 400.0));
    const Eigen::Vector3d in_projector = ray / ray.z() * depth;
    out.push_back({pixel + Eigen::Vector2d(noise(rng), noise(rng)), gfx3_from_projector * in_projector});
  }
  return out;
}

TEST(ProjectionMatrixDlt, IsExactWithoutNoiseOrDistortion) {
  Scene s;
  s.model = CameraModel({1920, 1080}, {2000, 1995, 962.5, 535.0});
  const auto points = dome(s, 200, 0.0, 1);
  auto p = projection_matrix_dlt(points);
  ASSERT_TRUE(p);
  for (const auto& c : points) {
    EXPECT_NEAR(((*p) * c.gfx3.homogeneous()).hnormalized().x(), c.pro2.x(), 1e-6);
    EXPECT_NEAR(((*p) * c.gfx3.homogeneous()).hnormalized().y(), c.pro2.y(), 1e-6);
  }
  const ProjectionDecomposition d = decompose_projection(*p);
  EXPECT_NEAR(d.K(0, 0), 2000, 1e-4);
  EXPECT_NEAR(d.K(1, 1), 1995, 1e-4);
  EXPECT_NEAR(d.K(0, 2), 962.5, 1e-4);
  EXPECT_NEAR(d.K(1, 2), 535.0, 1e-4);
  EXPECT_NEAR(d.K(0, 1), 0, 1e-6);
  EXPECT_LT((d.R - s.projector_from_gfx3.rotation_matrix()).norm(), 1e-8);
  EXPECT_LT((d.t - s.projector_from_gfx3.translation).norm(), 1e-5);
  // The same P scaled by a negative number decomposes the same way.
  const ProjectionDecomposition flipped = decompose_projection(-3.0 * *p);
  EXPECT_LT((flipped.K - d.K).norm(), 1e-6);
  EXPECT_LT((flipped.R - d.R).norm(), 1e-9);
}

TEST(CalibrateProjector, RecoversTheModelFromNoisyPoints) {
  const Scene s;
  auto points = dome(s, 1500, 0.15, 2);
  // A few gross outliers, as a mis-triangulated circle would give.
  for (int i = 0; i < 15; ++i) points[static_cast<size_t>(i * 97)].pro2 += Eigen::Vector2d(25, -18);
  auto result = calibrate_projector(points, {1920, 1080}, {});
  ASSERT_TRUE(result) << result.error().message;
  const auto& k = result->model.intrinsics();
  EXPECT_NEAR(k.fx, 2000, 2000 * 0.003);
  EXPECT_NEAR(k.fy, 1995, 1995 * 0.003);
  EXPECT_NEAR(k.cx, 962.5, 3);
  EXPECT_NEAR(k.cy, 535.0, 3);
  EXPECT_NEAR(result->model.distortion().k1, 0.01, 0.005);
  EXPECT_EQ(result->model.distortion().k2, 0.0);  // held: see ProjectorCalibrationOptions
  const Eigen::Vector3d centre = result->projector_from_gfx3.inverse().translation;
  EXPECT_LT((centre - s.projector_from_gfx3.inverse().translation).norm(), 1.0);
  EXPECT_LT(result->rms_px, 0.23);  // the noise alone: 0.15 px per axis is 0.21 px in 2-D
  EXPECT_EQ(result->points, 1500);
  EXPECT_LE(result->points_used, 1500 - 15);  // the outliers were dropped
  EXPECT_GE(result->points_used, 1450);
}

TEST(CalibrateProjector, RefusesAFlatSurfaceWithAReason) {
  Scene s;
  s.model = CameraModel({1920, 1080}, {2000, 2000, 960, 540});
  std::vector<ProjectorCorrespondence> plane;
  const Rigid3d gfx3_from_projector = s.projector_from_gfx3.inverse();
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d pixel(100 + (i % 20) * 85, 80 + (i / 20) * 60);
    const Eigen::Vector3d ray = *s.model.unproject(pixel);
    plane.push_back({pixel, gfx3_from_projector * (ray / ray.z() * 350)});
  }
  auto result = calibrate_projector(plane, {1920, 1080}, {});
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("plane"), std::string::npos) << result.error().message;
}

TEST(CalibrateProjector, NeedsEnoughPoints) {
  const Scene s;
  auto result = calibrate_projector(dome(s, 20, 0.1, 3), {1920, 1080}, {});
  ASSERT_FALSE(result);
  EXPECT_NE(result.error().message.find("at least 50"), std::string::npos) << result.error().message;
}

}  // namespace
}  // namespace touchshell::calib
