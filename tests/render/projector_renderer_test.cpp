// Drawing through the virtual projector, offscreen on EGL's surfaceless platform (llvmpipe
// here and in CI): what is drawn at a GFX3 point lands on the projector pixel the camera
// model gives, and, through the simulated rig, where the lookup table says the cameras see it.
#include "touchshell/render/projector_renderer.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/eval/render_eval.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/sim/rig.h"

namespace touchshell::render {
namespace {

GlContext& context() {
  static std::unique_ptr<GlContext> c = [] {
    auto made = GlContext::create_offscreen();
    if (!made) throw std::runtime_error(made.error().message);
    return std::move(*made);
  }();
  return *c;
}

// The brightness-weighted centroid of `grey` in a window around `near`, above `floor`.
std::optional<Eigen::Vector2d> centroid(const cv::Mat& grey, const Eigen::Vector2d& near, int half, double floor) {
  double sum = 0, sx = 0, sy = 0;
  for (int y = static_cast<int>(near.y()) - half; y <= static_cast<int>(near.y()) + half; ++y) {
    for (int x = static_cast<int>(near.x()) - half; x <= static_cast<int>(near.x()) + half; ++x) {
      if (x < 0 || y < 0 || x >= grey.cols || y >= grey.rows) continue;
      const double v = grey.type() == CV_32F ? grey.at<float>(y, x) : grey.at<uint8_t>(y, x);
      if (v <= floor) continue;
      sum += v - floor, sx += (v - floor) * x, sy += (v - floor) * y;
    }
  }
  if (!(sum > 0)) return std::nullopt;
  return Eigen::Vector2d(sx / sum, sy / sum);
}

TEST(GlContext, OpensOffscreen) {
  EXPECT_FALSE(context().renderer().empty());
  EXPECT_NE(context().version().find("OpenGL ES 3"), std::string::npos) << context().version();
}

TEST(ProjectorRenderer, DotsLandWhereTheCameraModelProjectsThemLensIncluded) {
  context();
  VirtualProjector v;
  v.model = CameraModel({640, 360}, {700, 705, 322.5, 171.0}, {-0.08, 0.02, 0.001, -0.0005, 0});
  v.projector_from_gfx3 = Rigid3d(Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.3, 1, 0).normalized()).toRotationMatrix(), Eigen::Vector3d(5, -3, 20));
  auto r = ProjectorRenderer::create(v);
  ASSERT_TRUE(r) << r.error().message;
  // A grid of points 400 mm away, spread over the whole image.
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector2d> expected;
  for (int j = -3; j <= 3; ++j) {
    for (int i = -5; i <= 5; ++i) {
      const Eigen::Vector3d in_projector(i * 32.0, j * 26.0, 400);
      const auto pixel = v.model.project(in_projector);
      ASSERT_TRUE(pixel);
      points.push_back((v.projector_from_gfx3.inverse() * in_projector).cast<float>());
      expected.push_back(*pixel);
    }
  }
  ASSERT_TRUE((*r)->clear());
  ASSERT_TRUE((*r)->draw_dots(points, 5, cv::Scalar(255, 255, 255)));
  auto image = (*r)->read_back();
  ASSERT_TRUE(image) << image.error().message;
  ASSERT_EQ(image->cols, 640);
  cv::Mat grey;
  cv::cvtColor(*image, grey, cv::COLOR_BGR2GRAY);
  double worst = 0, sum = 0;
  for (size_t k = 0; k < expected.size(); ++k) {
    const auto c = centroid(grey, expected[k], 6, 0);
    ASSERT_TRUE(c) << "no dot near " << expected[k].transpose();
    worst = std::max(worst, (*c - expected[k]).norm());
    sum += (*c - expected[k]).norm();
  }
  // A 5 px dot is about 20 whole pixels, in or out: its centroid moves by up to about a
  // third of a pixel with where the centre falls in its pixel, and by a tenth on average.
  // A wrong lens term would move the corners by pixels.
  EXPECT_LT(worst, 0.35);
  EXPECT_LT(sum / static_cast<double>(expected.size()), 0.15);
}

TEST(ProjectorRenderer, DrawsTargetsAndImagesTheRightWayUp) {
  context();
  VirtualProjector v;
  v.model = CameraModel({320, 180}, {300, 300, 160, 90}, {});
  auto r = ProjectorRenderer::create(v);
  ASSERT_TRUE(r);
  ASSERT_TRUE((*r)->clear());
  ASSERT_TRUE((*r)->draw_target({100, 60}, cv::Scalar(255, 255, 255)));
  auto target = (*r)->read_back();
  ASSERT_TRUE(target);
  cv::Mat grey;
  cv::cvtColor(*target, grey, cv::COLOR_BGR2GRAY);
  const auto c = centroid(grey, {100, 60}, 50, 0);
  ASSERT_TRUE(c);
  EXPECT_LT((*c - Eigen::Vector2d(100, 60)).norm(), 0.5);  // symmetric about its centre
  EXPECT_GT(grey.at<uint8_t>(60, 100 + 24), 128);           // on the middle ring
  EXPECT_EQ(grey.at<uint8_t>(60 + 13, 100 + 13), 0);        // between rings (radius 18), off the cross

  // An image shown whole keeps its top at the top and its colours.
  cv::Mat picture(180, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::rectangle(picture, cv::Rect(0, 0, 320, 20), cv::Scalar(0, 0, 255), cv::FILLED);  // red band on top
  ASSERT_TRUE((*r)->draw_image(picture));
  auto shown = (*r)->read_back();
  ASSERT_TRUE(shown);
  EXPECT_EQ(shown->at<cv::Vec3b>(5, 160), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(shown->at<cv::Vec3b>(170, 160), cv::Vec3b(0, 0, 0));
  EXPECT_FALSE((*r)->draw_image(cv::Mat(4, 4, CV_32F)));
}

// The check: dots drawn at surface points through the virtual projector, shown by
// the sim projector, are seen by the sim cameras where the lookup table says those points
// appear (here the true projector and table; the calibration test does it with a
// calibration's).
TEST(ProjectorRenderer, ThroughTheSimRigTheCamerasSeeDotsWhereTheTableSays) {
  context();
  auto board = load_board(testing::source_dir() / "board/sim");
  ASSERT_TRUE(board) << board.error().message;
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  ASSERT_TRUE(rig) << rig.error().message;
  const sim::Truth& truth = (*rig)->truth();
  auto lut = eval::true_lookup_table(truth, "sim");
  ASSERT_TRUE(lut) << lut.error().message;
  VirtualProjector v;
  v.model = truth.projector().model;
  v.projector_from_gfx3 = truth.projector().projector_from_rig * truth.gfx3_from_rig().inverse();
  auto errors = eval::render_dot_errors(**rig, *lut, v);
  ASSERT_TRUE(errors) << errors.error().message;
  ASSERT_GT(errors->dots, 25);
  ASSERT_GT(errors->px.size(), 60u);
  std::sort(errors->px.begin(), errors->px.end());
  std::printf("dots seen %zu times: median %.3f px, worst %.3f px from where the table says\n", errors->px.size(),
              errors->px[errors->px.size() / 2], errors->px.back());
  // The bound is 1.5 px; held at about 1.5 times the worst of seeds 1 to 3 of the
  // board (worst 0.32 to 0.37 px, median 0.084 to 0.089 px), so that a regression fails.
  EXPECT_LT(errors->px.back(), 0.56);
  EXPECT_LT(errors->px[errors->px.size() / 2], 0.135);
}

}  // namespace
}  // namespace touchshell::render
