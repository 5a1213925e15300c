#include "touchshell/core/camera_model.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <random>

namespace touchshell {
namespace {

struct Lens {
  const char* name;
  CameraModel model;
};
// Names the parameter in test listings instead of dumping its bytes.
void PrintTo(const Lens& lens, std::ostream* os) { *os << lens.name; }

// The lenses the rig uses, plus extremes: no distortion, a sim camera, the projector, and a
// strong wide-angle lens with tangential terms.
std::vector<Lens> lenses() {
  return {
      {"pinhole", CameraModel({640, 480}, {520, 520, 319.5, 239.5})},
      {"sim_camera", CameraModel({640, 480}, {520, 521, 322.5, 236.0},
                                 {-0.12, 0.08, 0.0005, -0.0003, -0.02})},
      {"projector", CameraModel({1920, 1080}, {2000, 2000, 959.5, 760.0}, {0.01, 0, 0, 0, 0})},
      {"strong", CameraModel({640, 480}, {400, 405, 330, 230}, {-0.3, 0.1, 0.001, -0.001, -0.01})},
  };
}

// 0, step, 2 step, ... and the last index n - 1.
std::vector<int> grid(int n, int step) {
  std::vector<int> out;
  for (int i = 0; i < n - 1; i += step) out.push_back(i);
  out.push_back(n - 1);
  return out;
}

class CameraModelLens : public ::testing::TestWithParam<Lens> {};

INSTANTIATE_TEST_SUITE_P(Lenses, CameraModelLens, ::testing::ValuesIn(lenses()),
                         [](const auto& test_info) { return std::string(test_info.param.name); });

// Every 16th pixel including the last row and column, at depths from 1 cm to 10 m.
TEST_P(CameraModelLens, PixelRoundTripOverGridAndDepths) {
  const CameraModel& cam = GetParam().model;
  const auto size = cam.size();
  double worst = 0;
  for (int y : grid(size.height, 16)) {
    for (int x : grid(size.width, 16)) {
      const Eigen::Vector2d pixel(x, y);
      auto ray = cam.unproject(pixel);
      ASSERT_TRUE(ray) << "unproject failed at " << x << "," << y;
      EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
      EXPECT_GT(ray->z(), 0.0);
      for (double depth : {10.0, 100.0, 1000.0, 10000.0}) {
        auto back = cam.project(*ray * depth);
        ASSERT_TRUE(back);
        worst = std::max(worst, (*back - pixel).norm());
      }
    }
  }
  // Undistortion stops at 1e-14 in normalized units (~1e-11 px at these focal lengths);
  // scaling the ray by the depth and dividing again costs a few ulps. 1e-8 px is far below
  // anything the calibration can measure and far above the arithmetic noise.
  EXPECT_LT(worst, 1e-8);
}

TEST_P(CameraModelLens, PointRoundTripKeepsDirection) {
  const CameraModel& cam = GetParam().model;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> px(0, cam.size().width - 1), py(0, cam.size().height - 1);
  for (int i = 0; i < 500; ++i) {
    auto ray = cam.unproject({px(rng), py(rng)});
    ASSERT_TRUE(ray);
    const Eigen::Vector3d point = *ray * (50.0 + i);
    auto pixel = cam.project(point);
    ASSERT_TRUE(pixel);
    auto again = cam.unproject(*pixel);
    ASSERT_TRUE(again);
    // Angles of 1e-10 rad are ~5e-8 px at f = 500: round-off only.
    EXPECT_LT(std::acos(std::min(1.0, again->dot(point.normalized()))), 1e-7);
  }
}

// cv::projectPoints evaluates the same polynomial in double precision, so the two agree to
// rounding: 1e-9 px is ~1e-12 relative to the pixel coordinates.
TEST_P(CameraModelLens, ProjectMatchesOpenCV) {
  const CameraModel& cam = GetParam().model;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> lateral(-0.6, 0.6), depth(0.05, 20.0);
  std::vector<cv::Point3d> points;
  while (points.size() < 2000) {
    const double z = depth(rng);
    const Eigen::Vector3d p(lateral(rng) * z, lateral(rng) * z, z);
    if (cam.project(p)) points.emplace_back(p.x(), p.y(), p.z());
  }
  cv::Mat K(3, 3, CV_64F);
  cv::eigen2cv(cam.K(), K);
  const auto& d = cam.distortion();
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, expected);
  for (size_t i = 0; i < points.size(); ++i) {
    auto pixel = cam.project({points[i].x, points[i].y, points[i].z});
    ASSERT_TRUE(pixel);
    EXPECT_NEAR(pixel->x(), expected[i].x, 1e-9);
    EXPECT_NEAR(pixel->y(), expected[i].y, 1e-9);
  }
}

// cv::undistortPoints iterates a fixed-point map; run to convergence (many iterations, tiny
// epsilon) it finds the same inverse. Its linear convergence leaves ~1e-12 in normalized
// units on these lenses, so 1e-9 (~5e-7 px) is a safe bound that still catches any real
// difference in the model.
TEST_P(CameraModelLens, UnprojectMatchesOpenCVUndistortPoints) {
  const CameraModel& cam = GetParam().model;
  cv::Mat K(3, 3, CV_64F);
  cv::eigen2cv(cam.K(), K);
  const auto& d = cam.distortion();
  const cv::Mat dist = (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
  std::vector<cv::Point2d> pixels;
  for (int y = 0; y < cam.size().height; y += 20) {
    for (int x = 0; x < cam.size().width; x += 20) pixels.emplace_back(x, y);
  }
  std::vector<cv::Point2d> converged, default_iterations;
  cv::undistortPoints(pixels, converged, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 1000, 1e-16));
  cv::undistortPoints(pixels, default_iterations, K, dist);
  double ours_worst = 0, opencv_default_worst = 0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector2d pixel(pixels[i].x, pixels[i].y);
    auto n = cam.normalized_from_pixel(pixel);
    ASSERT_TRUE(n);
    EXPECT_NEAR(n->x(), converged[i].x, 1e-9) << "at pixel " << pixels[i];
    EXPECT_NEAR(n->y(), converged[i].y, 1e-9) << "at pixel " << pixels[i];
    // How well each inverse re-distorts onto the pixel it came from.
    ours_worst = std::max(ours_worst, (cam.pixel_from_normalized(*n) - pixel).norm());
    const Eigen::Vector2d cv_default(default_iterations[i].x, default_iterations[i].y);
    opencv_default_worst =
        std::max(opencv_default_worst, (cam.pixel_from_normalized(cv_default) - pixel).norm());
  }
  EXPECT_LT(ours_worst, 1e-8);
  // Newton is never worse than OpenCV's default of a few fixed-point steps.
  EXPECT_LE(ours_worst, opencv_default_worst + 1e-12);
}

TEST(CameraModel, CheiralityRejectsPointsBehindOrOnTheCameraPlane) {
  const CameraModel cam({640, 480}, {500, 500, 320, 240});
  EXPECT_FALSE(cam.project({0.1, 0.1, -1.0}));
  EXPECT_FALSE(cam.project({0.1, 0.1, 0.0}));
  EXPECT_FALSE(cam.project({0.0, 0.0, std::nan("")}));
  EXPECT_TRUE(cam.project({0.1, 0.1, 1e-6}));
}

TEST(CameraModel, MonotonicRadiusOfPureK1IsClosedForm) {
  // slope = 1 + 3 k1 s: zero at s = -1 / (3 k1).
  EXPECT_NEAR(max_monotonic_radius_squared({-0.5, 0, 0, 0, 0}), 2.0 / 3.0, 1e-12);
  EXPECT_TRUE(std::isinf(max_monotonic_radius_squared({0.1, 0.01, 0, 0, 0.001})));
  EXPECT_TRUE(std::isinf(max_monotonic_radius_squared({})));
  // k3 < 0 always folds eventually; the root must zero the slope.
  const Distortion d{-0.12, 0.08, 0, 0, -0.02};
  const double s = max_monotonic_radius_squared(d);
  ASSERT_TRUE(std::isfinite(s));
  EXPECT_NEAR(1 + 3 * d.k1 * s + 5 * d.k2 * s * s + 7 * d.k3 * s * s * s, 0.0, 1e-9);
}

TEST(CameraModel, ProjectRejectsPointsBeyondTheFold) {
  // With k1 = -0.5 the lens folds at r^2 = 2/3: a point at r = 1 would otherwise be imaged
  // at r_d = 0.5, inside the image, although no real lens images it there.
  const CameraModel cam({640, 480}, {300, 300, 320, 240}, {-0.5, 0, 0, 0, 0});
  EXPECT_FALSE(cam.project({1.0, 0.0, 1.0}));
  EXPECT_TRUE(cam.project({0.8, 0.0, 1.0}));
}

TEST(CameraModel, ContainsUsesPixelCentresAtIntegers) {
  const CameraModel cam({640, 480}, {500, 500, 320, 240});
  EXPECT_TRUE(cam.contains({-0.5, -0.5}));
  EXPECT_TRUE(cam.contains({639.49, 479.49}));
  EXPECT_FALSE(cam.contains({639.5, 10}));
  EXPECT_FALSE(cam.contains({10, -0.51}));
}

TEST(CameraModel, CreateNamesTheBadValue) {
  auto bad_size = CameraModel::create({0, 480}, {500, 500, 320, 240});
  ASSERT_FALSE(bad_size);
  EXPECT_NE(bad_size.error().message.find("resolution"), std::string::npos);
  auto bad_focal = CameraModel::create({640, 480}, {-5, 500, 320, 240});
  ASSERT_FALSE(bad_focal);
  EXPECT_NE(bad_focal.error().message.find("focal"), std::string::npos);
  EXPECT_TRUE(CameraModel::create({640, 480}, {500, 500, 320, 240}));
}


TEST(GlProjection, LandsWhereThePinholeProjects) {
  const CameraModel model({1920, 1080}, {2000, 1990, 970.3, 520.8});
  const Eigen::Matrix4d p = gl_projection(model, 10, 2000);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, 0, 300), Eigen::Vector3d(-120, 40, 350), Eigen::Vector3d(90, -60, 1500)}) {
    const Eigen::Vector4d clip = p * Eigen::Vector4d(x.x(), -x.y(), -x.z(), 1);
    const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
    const Eigen::Vector2d pixel((ndc.x() + 1) / 2 * 1920 - 0.5, (1 - ndc.y()) / 2 * 1080 - 0.5);
    const Eigen::Vector2d expected = *model.project(x);
    EXPECT_NEAR(pixel.x(), expected.x(), 1e-9);
    EXPECT_NEAR(pixel.y(), expected.y(), 1e-9);
    EXPECT_GT(ndc.z(), -1);
    EXPECT_LT(ndc.z(), 1);
  }
  // The near and far planes map to the ends of the depth range.
  const Eigen::Vector4d at_near = p * Eigen::Vector4d(0, 0, -10, 1), at_far = p * Eigen::Vector4d(0, 0, -2000, 1);
  EXPECT_NEAR(at_near.z() / at_near.w(), -1, 1e-9);
  EXPECT_NEAR(at_far.z() / at_far.w(), 1, 1e-9);
}

}  // namespace
}  // namespace touchshell
