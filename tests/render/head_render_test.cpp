// The head drawn through the virtual projector: golden images of its poses, what each pose
// changes and where, and the other display modes. The projector and the shell are the sim
// board's true ones, so these pictures do not depend on a calibration.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "golden_image.h"
#include "test_support.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/scene.h"
#include "true_head_scene.h"

namespace touchshell::render {
namespace {

using testing::face_box_quarter;

testing::TrueHeadScene& fixture() { return testing::true_head_scene(); }

cv::Mat render_pose(const std::string& pose) { return testing::draw_face_quarter(*named_pose(pose)); }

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
  const cv::Rect mouth = face_box_quarter(-30, 30, L.mouth_y - 12, L.mouth_y + 12), forehead = face_box_quarter(-40, 40, 30, 60);
  const cv::Rect left_eye = face_box_quarter(L.eye_x - 14, L.eye_x + 14, -7, 7), right_eye = face_box_quarter(-L.eye_x - 14, -L.eye_x + 14, -7, 7);
  const cv::Rect left_lower = face_box_quarter(10, 55, L.mouth_y - 25, L.mouth_y + 10), right_lower = face_box_quarter(-55, -10, L.mouth_y - 25, L.mouth_y + 10);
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
  testing::TrueHeadScene& f = fixture();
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
  testing::TrueHeadScene& f = fixture();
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
  // The web certificate's fingerprint in small print at the bottom, whole on the screen
  // (wrapped if it must be), and nothing else moved.
  const std::string fingerprint = "Panel certificate SHA-256 9C:6E:4C:E2:2E:C2:18:3F:FE:F5:0D:7C:F6:19:03:16 CB:58:31:5D:11:0E:5C:0A:3C:D9:D1:C6:C4:8B:EA:BB";
  const cv::Mat plain = calibration_needed_picture({1920, 1080}, "x"), printed = calibration_needed_picture({1920, 1080}, "x", fingerprint);
  cv::Mat difference, changed;
  cv::absdiff(plain, printed, difference);
  cv::cvtColor(difference, changed, cv::COLOR_BGR2GRAY);
  const cv::Rect print = cv::boundingRect(changed > 0);
  EXPECT_GT(print.y, 900) << "only the bottom changed";
  EXPECT_GT(print.x, 40) << "not cut at the left";
  EXPECT_LT(print.x + print.width, 1880) << "not cut at the right";
  EXPECT_GT(print.width, 1000) << "the whole fingerprint, not a part of it";
  scene.screen = Screen::target;
  scene.target_pro2 = {700, 400};
  ASSERT_TRUE(draw_scene(*f.renderer, scene));
  const cv::Mat target = *f.renderer->read_back();
  EXPECT_GT(target.at<cv::Vec3b>(400, 700 + 24)[1], 128);
  scene.screen = Screen::image;
  EXPECT_FALSE(draw_scene(*f.renderer, scene));  // no image given: an error, not a black frame
}

TEST(Scene, DrawStepShowsTheNewestStateAndCalibrationNeededBeforeAny) {
  testing::TrueHeadScene& f = fixture();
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
