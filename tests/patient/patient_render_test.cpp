// The patient's face through the virtual projector: normal against a left facial palsy of 2
// (golden images, and where they differ: the left lower face, not the forehead).
#include <gtest/gtest.h>

#include "golden_image.h"
#include "test_support.h"
#include "touchshell/patient/patient.h"
#include "touchshell/render/head_generator.h"
#include "true_head_scene.h"

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kS = 1'000'000'000;

TEST(PatientFace, PalsyTwoOnTheLeftChangesTheLeftLowerFaceAndSparesTheForehead) {
  PatientOptions still;
  still.idle_life = false;  // no blinks or eye movements: the images show the findings alone
  Patient patient(still, testing::true_head_scene().fitted.content, nullptr, nullptr, nullptr);
  const cv::Mat normal = testing::draw_face_quarter(patient.weights(0));
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.facial_palsy = 2;
  ASSERT_TRUE(patient.set_findings(f, kS));
  const cv::Mat palsy = testing::draw_face_quarter(patient.weights(3 * kS));  // the blend is over
  testing::expect_matches_golden(testing::source_dir() / "tests/patient/golden/normal.png", normal);
  testing::expect_matches_golden(testing::source_dir() / "tests/patient/golden/palsy2_left.png", palsy);
  const render::FaceLayout& L = render::default_face_layout();
  const cv::Rect left_lower = testing::face_box_quarter(5, 60, L.mouth_y - 30, L.mouth_y + 15), right_lower = testing::face_box_quarter(-60, -5, L.mouth_y - 30, L.mouth_y + 15);
  const cv::Rect forehead = testing::face_box_quarter(-60, 60, 25, 70);
  ASSERT_GT(left_lower.area(), 100);
  EXPECT_GT(testing::mean_difference(palsy, normal, left_lower), 2.0);
  EXPECT_GT(testing::mean_difference(palsy, normal, left_lower), 3 * testing::mean_difference(palsy, normal, right_lower));
  EXPECT_LT(testing::mean_difference(palsy, normal, forehead), 0.05);  // a central palsy spares the forehead
}

}  // namespace
}  // namespace touchshell::patient
