// The head drawn through the virtual projector: golden images of its poses, what each pose
// changes and where, and the other display modes. The projector and the shell are the sim
// board's true ones, so these pictures do not depend on a calibration.
#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "golden_image.h"
#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/projector_renderer.h"
#include "touchshell/render/scene.h"
#include "touchshell/sim/rig.h"

namespace touchshell::render {
namespace {

struct Fixture {
  std::unique_ptr<GlContext> context;
  VirtualProjector projector;
  FittedHead fitted;
  std::unique_ptr<ProjectorRenderer> renderer;
};

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    auto context = GlContext::create_offscreen();
    if (!context) throw std::runtime_error(context.error().message);
    x.context = std::move(*context);
    auto board = load_board(testing::source_dir() / "board/sim");
    if (!board) throw std::runtime_error(board.error().message);
    SteppedClock clock;
    auto rig = sim::Rig::create(*board, clock);
    if (!rig) throw std::runtime_error(rig.error().message);
    const sim::Truth& truth = (*rig)->truth();
    x.projector.model = truth.projector().model;
    x.projector.projector_from_gfx3 = truth.projector().projector_from_rig * truth.gfx3_from_rig().inverse();
    const TriangleMesh shell = transformed(truth.surface_rig(), 1.0, truth.gfx3_from_rig());
    auto fitted = fit_to_surface(generate_default_head(), shell, face_frame_from_projector(x.projector.projector_from_gfx3));
    if (!fitted) throw std::runtime_error(fitted.error().message);
    x.fitted = std::move(*fitted);
    auto renderer = ProjectorRenderer::create(x.projector);
    if (!renderer) throw std::runtime_error(renderer.error().message);
    x.renderer = std::move(*renderer);
    if (auto s = x.renderer->set_content(x.fitted.content); !s) throw std::runtime_error(s.error().message);
    return x;
  }();
  return f;
}

// The projector image of a pose, as stored: a quarter of the projector's size each way.
cv::Mat render_pose(const std::string& pose) {
  Fixture& f = fixture();
  SceneState scene;
  scene.weights = *named_pose(pose);
  if (auto s = draw_scene(*f.renderer, scene); !s) throw std::runtime_error(s.error().message);
  auto image = f.renderer->read_back();
  if (!image) throw std::runtime_error(image.error().message);
  cv::Mat small;
  cv::resize(*image, small, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
  return small;
}

// The box of the quarter-size image that holds the skin within a face-coordinate box.
cv::Rect face_box(double x0, double x1, double y0, double y1) {
  Fixture& f = fixture();
  const FaceLayout& L = default_face_layout();
  for (const ContentPart& p : f.fitted.content.parts) {
    if (p.name != kSkinPart) continue;
    cv::Rect2d box;
    bool any = false;
    for (size_t i = 0; i < p.positions.size(); ++i) {
      const double x = L.x_min + p.uvs[i].x() * (L.x_max - L.x_min), y = L.y_max - p.uvs[i].y() * (L.y_max - L.y_min);
      if (x < x0 || x > x1 || y < y0 || y > y1) continue;
      const auto px = f.projector.model.project(f.projector.projector_from_gfx3 * p.positions[i].cast<double>());
      if (!px) continue;
      const cv::Rect2d r(px->x() / 4, px->y() / 4, 1, 1);
      box = any ? (box | r) : r;
      any = true;
    }
    if (any) return cv::Rect(box) & cv::Rect(0, 0, 480, 270);
  }
  return {};
}

// Golden images in tests/render/golden, a quarter of the projector's size; the tolerance and
// how to remake them: tests/support/golden_image.h.
TEST(HeadGolden, PosesMatchTheirGoldenImages) {
  for (const char* pose : {"neutral", "lips_spread", "eyes_closed", "gaze_left", "gaze_right", "droop_left"}) {
    testing::expect_matches_golden(testing::source_dir() / "tests/render/golden" / (std::string(pose) + ".png"), render_pose(pose));
  }
}

// What each pose changes, and where: these hold whatever the golden files say.
TEST(HeadRender, EachPoseChangesItsOwnPartOfTheFace) {
  const FaceLayout& L = default_face_layout();
  const cv::Mat neutral = render_pose("neutral");
  const cv::Rect mouth = face_box(-30, 30, L.mouth_y - 12, L.mouth_y + 12), forehead = face_box(-40, 40, 30, 60);
  const cv::Rect left_eye = face_box(L.eye_x - 14, L.eye_x + 14, -7, 7), right_eye = face_box(-L.eye_x - 14, -L.eye_x + 14, -7, 7);
  const cv::Rect left_lower = face_box(10, 55, L.mouth_y - 25, L.mouth_y + 10), right_lower = face_box(-55, -10, L.mouth_y - 25, L.mouth_y + 10);
  ASSERT_GT(mouth.area(), 50);
  ASSERT_GT(left_eye.area(), 20);

  const cv::Mat lips = render_pose("lips_spread");
  EXPECT_GT(testing::mean_difference(lips, neutral, mouth), 8.0);
  EXPECT_LT(testing::mean_difference(lips, neutral, forehead), 0.01);
  // Teeth show: bright pixels appear in the mouth.
  cv::Mat lips_grey, neutral_grey;
  cv::cvtColor(lips(mouth), lips_grey, cv::COLOR_BGR2GRAY);
  cv::cvtColor(neutral(mouth), neutral_grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(lips_grey > 210), cv::countNonZero(neutral_grey > 210) + 10);

  // Closed eyes: the whites are gone.
  const cv::Mat closed = render_pose("eyes_closed");
  for (const cv::Rect& eye : {left_eye, right_eye}) {
    cv::Mat open_grey, closed_grey;
    cv::cvtColor(neutral(eye), open_grey, cv::COLOR_BGR2GRAY);
    cv::cvtColor(closed(eye), closed_grey, cv::COLOR_BGR2GRAY);
    EXPECT_GT(cv::countNonZero(open_grey > 215), 5);
    EXPECT_EQ(cv::countNonZero(closed_grey > 215), 0);
  }

  // Gaze to the patient's left moves the dark iris toward the patient's left, which the
  // projector behind the face has on its image's left (-x).
  const auto iris_x = [](const cv::Mat& image, const cv::Rect& eye) {
    cv::Mat grey;
    cv::cvtColor(image(eye), grey, cv::COLOR_BGR2GRAY);
    const cv::Moments m = cv::moments(grey < 90, true);
    return m.m00 > 0 ? eye.x + m.m10 / m.m00 : -1.0;
  };
  const cv::Mat left = render_pose("gaze_left"), right = render_pose("gaze_right");
  for (const cv::Rect& eye : {left_eye, right_eye}) {
    EXPECT_LT(iris_x(left, eye), iris_x(neutral, eye) - 0.5);
    EXPECT_GT(iris_x(right, eye), iris_x(neutral, eye) + 0.5);
  }

  // A left droop changes the patient's left lower face (image left) and spares the right and
  // the forehead.
  const cv::Mat droop = render_pose("droop_left");
  const cv::Rect patient_left = left_lower.x < right_lower.x ? left_lower : right_lower;
  EXPECT_LT(left_lower.x, right_lower.x) << "the patient's left is on the image's left";
  EXPECT_GT(testing::mean_difference(droop, neutral, patient_left), 3 * testing::mean_difference(droop, neutral, right_lower));
  EXPECT_LT(testing::mean_difference(droop, neutral, forehead), 0.01);
}

TEST(Scene, TouchMaskAndRippleDrawOverTheFace) {
  Fixture& f = fixture();
  SceneState scene;
  const Eigen::Vector3f nose = f.fitted.content.landmarks.nose_tip;
  const auto px = f.projector.model.project(f.projector.projector_from_gfx3 * nose.cast<double>());
  ASSERT_TRUE(px);
  ASSERT_TRUE(draw_scene(*f.renderer, scene));
  const cv::Mat plain = *f.renderer->read_back();
  scene.touches = {{nose, 16, 0.25}};
  scene.touch_mask = true;
  ASSERT_TRUE(draw_scene(*f.renderer, scene));
  const cv::Mat masked = *f.renderer->read_back();
  const cv::Point at(static_cast<int>(px->x()), static_cast<int>(px->y()));
  EXPECT_GT(cv::norm(masked.at<cv::Vec3b>(at), plain.at<cv::Vec3b>(at)), 40.0);  // the mask covers the touch
  const cv::Point away = at + cv::Point(200, 0);
  EXPECT_EQ(masked.at<cv::Vec3b>(away), plain.at<cv::Vec3b>(away));
  scene.touch_mask = false;
  scene.ripple = true;
  ASSERT_TRUE(draw_scene(*f.renderer, scene));
  const cv::Mat rippled = *f.renderer->read_back();
  cv::Mat d;
  cv::absdiff(rippled, plain, d);
  cv::cvtColor(d, d, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(d > 10), 100);                               // a ring
  EXPECT_EQ(rippled.at<cv::Vec3b>(at), plain.at<cv::Vec3b>(at));          // around the finger, not on it
}

TEST(Scene, CalibrationNeededAndTargetScreens) {
  Fixture& f = fixture();
  SceneState scene;
  scene.screen = Screen::calibration_needed;
  scene.reason = "The lookup table on disk is damaged.";
  ASSERT_TRUE(draw_scene(*f.renderer, scene));
  const cv::Mat needed = *f.renderer->read_back();
  cv::Mat grey;
  cv::cvtColor(needed, grey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::countNonZero(grey > 150), 2000);  // words
  EXPECT_LT(cv::mean(grey)[0], 60);               // on a dark screen
  EXPECT_EQ(calibration_needed_picture({640, 360}, "x").size(), cv::Size(640, 360));
  scene.screen = Screen::target;
  scene.target_pro2 = {700, 400};
  ASSERT_TRUE(draw_scene(*f.renderer, scene));
  const cv::Mat target = *f.renderer->read_back();
  EXPECT_GT(target.at<cv::Vec3b>(400, 700 + 24)[1], 128);
  scene.screen = Screen::image;
  EXPECT_FALSE(draw_scene(*f.renderer, scene));  // no image given: an error, not a black frame
}

TEST(Scene, DrawStepShowsTheNewestStateAndCalibrationNeededBeforeAny) {
  Fixture& f = fixture();
  Latest<SceneState> latest;
  DrawStep step = scene_draw_step(latest, "waiting for the first frame");
  ASSERT_TRUE(step(*f.renderer, {}));
  cv::Mat first = *f.renderer->read_back();
  EXPECT_LT(cv::mean(first)[0], 60);  // the dark calibration-needed screen
  SceneState face;
  latest.set(face);
  ASSERT_TRUE(step(*f.renderer, {}));
  cv::Mat second = *f.renderer->read_back();
  EXPECT_GT(cv::mean(second)[2], cv::mean(first)[2] + 20);  // skin is warm
}

}  // namespace
}  // namespace touchshell::render
