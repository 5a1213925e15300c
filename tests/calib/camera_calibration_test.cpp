#include "touchshell/calib/camera_calibration.h"

#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <random>

namespace touchshell::calib {
namespace {

// A synthetic scene (no simulator): three cameras around a board that takes many poses;
// the corners are the true projections plus Gaussian noise.
struct Scene {
  CheckerboardSpec spec{10, 7, 15.0};
  std::vector<CameraModel> models;
  std::vector<Rigid3d> camera_from_gfx3;
  std::vector<CameraObservations> observations;
};

// `charuco`: the board is a ChArUco board, so a view counts with the corners a camera sees:
// each camera keeps those in its image, and every other view loses the corners of its first
// four columns (a hand over them), numbered by their ids.
Scene make_scene(double noise_px, uint32_t seed, bool charuco = false) {
  Scene s;
  if (charuco) {
    s.spec.pattern = BoardPattern::charuco;
    s.spec.marker_mm = 11;
    s.spec.dictionary = "DICT_5X5_100";
  }
  s.models = {CameraModel({640, 480}, {600, 601, 322, 238}, {-0.12, 0.08, 0.0005, -0.0003, -0.02}),
              CameraModel({640, 480}, {594, 595, 317, 242}, {-0.11, 0.07, -0.0004, 0.0002, -0.015}),
              CameraModel({640, 480}, {606, 605, 320, 239}, {-0.13, 0.09, 0.0003, 0.0004, -0.025})};
  const Eigen::Vector3d target(0, 0, 250);
  s.camera_from_gfx3 = {Rigid3d(),
                        camera_from_world_look_at({120, 0, 0}, target, {0, -1, 0}),
                        camera_from_world_look_at({0, 100, -20}, target, {0, -1, 0})};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1, 1);
  std::normal_distribution<double> noise(0, noise_px);
  const auto object = board_points(s.spec);
  for (size_t c = 0; c < s.models.size(); ++c) s.observations.push_back({"cam" + std::to_string(c), {640, 480}, {}});
  for (int view = 0; view < 20; ++view) {
    const Eigen::Matrix3d tilt = (Eigen::AngleAxisd(unit(rng) * 0.5, Eigen::Vector3d::UnitX()) *
                                  Eigen::AngleAxisd(unit(rng) * 0.5, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(unit(rng) * 0.3, Eigen::Vector3d::UnitZ()))
                                     .toRotationMatrix();
    const Eigen::Vector3d centre(unit(rng) * 30, unit(rng) * 30, 250 + unit(rng) * 40);
    const Rigid3d gfx3_from_board(tilt, centre - tilt * Eigen::Vector3d(60, 37.5, 0));
    for (size_t c = 0; c < s.models.size(); ++c) {
      CornerView v{view, {}, {}};
      bool all_in = true;
      for (size_t k = 0; k < object.size(); ++k) {
        const auto& p = object[k];
        auto pixel = s.models[c].project(s.camera_from_gfx3[c] * (gfx3_from_board * Eigen::Vector3d(p.x, p.y, p.z)));
        const bool in = pixel && s.models[c].contains(*pixel);
        if (!in) all_in = false;
        if (charuco && (!in || (view % 2 == 1 && static_cast<int>(k) % s.spec.inner_x() < 4))) continue;
        if (charuco) v.ids.push_back(static_cast<int>(k));
        if (pixel) v.corners.emplace_back(pixel->x() + noise(rng), pixel->y() + noise(rng));
      }
      if (all_in || (charuco && v.corners.size() >= kMinCharucoCorners)) s.observations[c].views.push_back(std::move(v));
    }
  }
  return s;
}

// Calibrates the scene and holds every camera to the bounds below.
void expect_recovered(const Scene& scene) {
  auto result = calibrate_cameras(scene.observations, scene.spec, {});
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_TRUE(result->ok()) << result->failures.front();
  for (size_t c = 0; c < scene.models.size(); ++c) {
    const auto& est = result->cameras[c];
    const auto& k = est.model.intrinsics();
    const auto& kt = scene.models[c].intrinsics();
    // 0.1 px of corner noise over ~1,000 corners per camera: the focal length is known to
    // well under 0.2 % and the principal point to about a pixel. A pixel of principal point
    // is 1/600 rad = 0.1 deg of rotation, so this small scene (20 poses, 120 mm baseline)
    // cannot hold the rotation to the rig's 0.1 deg acceptance bound: over seeds 1-8 the
    // worst camera's error is 0.07-0.13 deg on amd64, and seed 1 gives 0.09 there and 0.14
    // on arm64 (its OpenCV and libm round differently). 0.2 deg still catches a wrong pose;
    // the rig's own bounds are held by touchshell calibrate's test (tests/cli/calibrate_test.cpp).
    EXPECT_NEAR(k.fx / kt.fx, 1.0, 2e-3) << est.name;
    EXPECT_NEAR(k.cx, kt.cx, 1.5) << est.name;
    EXPECT_NEAR(k.cy, kt.cy, 1.5) << est.name;
    EXPECT_LT(est.rms_px, 0.2) << est.name;  // the noise's RMS, 0.1 * sqrt(2), plus fit
    EXPECT_LT(rotation_difference_deg(est.camera_from_gfx3.rotation, scene.camera_from_gfx3[c].rotation), 0.2) << est.name;
    EXPECT_LT((est.camera_from_gfx3.inverse().translation - scene.camera_from_gfx3[c].inverse().translation).norm(), 0.5)
        << est.name;
  }
  EXPECT_EQ(result->pairs.size(), 3u);
  EXPECT_LT(result->joint_rms_px, 0.2);
}

TEST(CalibrateCameras, RecoversASyntheticRig) { expect_recovered(make_scene(0.1, 1)); }

// ChArUco views in part (cut by the image, half hidden by a hand): the same bounds as whole
// checkerboards, from fewer corners.
TEST(CalibrateCameras, RecoversASyntheticRigFromPartialChArUcoViews) {
  const Scene scene = make_scene(0.1, 1, /*charuco=*/true);
  size_t partial = 0;
  for (const auto& o : scene.observations) {
    for (const auto& v : o.views) partial += v.corners.size() < 54;
  }
  ASSERT_GT(partial, 20u) << "the scene has views in part";
  expect_recovered(scene);
  // A ChArUco spec that cannot be printed is refused, naming what is wrong.
  CheckerboardSpec bad = scene.spec;
  bad.dictionary = "DICT_4X4_10";
  auto refused = calibrate_cameras(scene.observations, bad, {});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("unknown ArUco dictionary \"DICT_4X4_10\""), std::string::npos) << refused.error().message;
}

// A ChArUco corner off the grid its neighbours make is dropped; its neighbours are kept, and
// so is one off by a fraction of a pixel (noise).
TEST(DropStrayCorners, DropsACornerOffItsNeighboursGrid) {
  CheckerboardSpec spec(10, 7, 15.0);
  spec.pattern = BoardPattern::charuco;
  spec.marker_mm = 11;
  spec.dictionary = "DICT_5X5_100";
  // The board seen tilted: a strong perspective, so that neighbours' midpoints would not do.
  const cv::Matx33d h(30, 6, 100, -4, 28, 80, 0.02, 0.01, 1);
  BoardCorners grid;
  for (int id = 0; id < spec.corner_count(); ++id) {
    const cv::Vec3d p = h * cv::Vec3d(id % spec.inner_x(), id / spec.inner_x(), 1);
    grid.points.emplace_back(static_cast<float>(p[0] / p[2]), static_cast<float>(p[1] / p[2]));
    grid.ids.push_back(id);
  }
  EXPECT_EQ(drop_stray_corners(grid, spec).size(), grid.size()) << "an exact grid keeps every corner";
  BoardCorners bent = grid;
  bent.points[22] += cv::Point2f(2.0f, -1.0f);  // inside the grid: eight neighbours
  bent.points[40] += cv::Point2f(0.3f, 0.2f);
  const BoardCorners kept = drop_stray_corners(bent, spec);
  ASSERT_EQ(kept.size(), grid.size() - 1);
  EXPECT_EQ(std::count(kept.ids.begin(), kept.ids.end(), 22), 0);
  EXPECT_EQ(std::count(kept.ids.begin(), kept.ids.end(), 40), 1);
}

TEST(CalibrateCameras, DropsAMisdetectedView) {
  Scene scene = make_scene(0.1, 2);
  auto& bad = scene.observations[1].views[3];
  std::reverse(bad.corners.begin(), bad.corners.begin() + 9);  // a row read backwards
  auto result = calibrate_cameras(scene.observations, scene.spec, {});
  ASSERT_TRUE(result && result->ok());
  const auto& views = result->cameras[1].views;
  const auto it = std::find_if(views.begin(), views.end(), [&](const ViewReport& v) { return v.view == bad.view; });
  ASSERT_NE(it, views.end());
  EXPECT_FALSE(it->used);
  EXPECT_NE(it->reason.find("over the limit"), std::string::npos) << it->reason;
  EXPECT_LT(result->cameras[1].rms_px, 0.2);
}

TEST(CalibrateCameras, ReportsACameraThatSharesNoViews) {
  Scene scene = make_scene(0.1, 3);
  for (auto& v : scene.observations[2].views) v.view += 1000;  // poses nobody else saw
  auto result = calibrate_cameras(scene.observations, scene.spec, {});
  ASSERT_TRUE(result);
  EXPECT_FALSE(result->ok());
  ASSERT_EQ(result->failures.size(), 1u);
  EXPECT_NE(result->failures[0].find("camera cam2: shares fewer than 3 board views"), std::string::npos)
      << result->failures[0];
}

TEST(CalibrateCameras, TooFewViewsNamesTheCamera) {
  Scene scene = make_scene(0.1, 4);
  scene.observations[0].views.resize(3);
  auto result = calibrate_cameras(scene.observations, scene.spec, {});
  ASSERT_TRUE(result);
  ASSERT_FALSE(result->ok());
  EXPECT_NE(result->failures[0].find("camera cam0: the board was found in 3 usable view(s)"), std::string::npos);
}

TEST(CalibrateCameras, RejectsBadOptions) {
  CameraCalibrationOptions options;
  options.min_views = 1;
  EXPECT_FALSE(calibrate_cameras(make_scene(0.1, 5).observations, CheckerboardSpec{10, 7, 15}, options));
  EXPECT_FALSE(calibrate_cameras({}, CheckerboardSpec{10, 7, 15}, {}));
}

// The board file names OpenCV's dictionaries; the numbers and sizes the core holds for them
// are OpenCV's own.
TEST(CalibrateCameras, TheArucoDictionariesAreOpenCVs) {
  for (const auto& d : aruco_dictionaries()) {
    const auto dictionary = cv::aruco::getPredefinedDictionary(d.opencv_id);
    EXPECT_EQ(dictionary->bytesList.rows, d.markers) << d.name;
  }
  EXPECT_EQ(aruco_dictionary("DICT_5X5_100")->opencv_id, cv::aruco::DICT_5X5_100);
  EXPECT_EQ(aruco_dictionary("DICT_APRILTAG_36h11")->opencv_id, cv::aruco::DICT_APRILTAG_36h11);
}

}  // namespace
}  // namespace touchshell::calib
