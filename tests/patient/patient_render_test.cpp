// The patient's face through the virtual projector: normal against a left facial palsy of 2
// (golden images, and where they differ: the left lower face, not the forehead).
#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "golden_image.h"
#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/patient/patient.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/scene.h"
#include "touchshell/sim/rig.h"

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kS = 1'000'000'000;

struct Fixture {
  std::unique_ptr<render::GlContext> context;
  render::VirtualProjector projector;
  render::FittedHead fitted;
  std::unique_ptr<render::ProjectorRenderer> renderer;
};

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    auto context = render::GlContext::create_offscreen();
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
    auto fitted = render::fit_to_surface(render::generate_default_head(), transformed(truth.surface_rig(), 1.0, truth.gfx3_from_rig()),
                                         render::face_frame_from_projector(x.projector.projector_from_gfx3));
    if (!fitted) throw std::runtime_error(fitted.error().message);
    x.fitted = std::move(*fitted);
    auto renderer = render::ProjectorRenderer::create(x.projector);
    if (!renderer) throw std::runtime_error(renderer.error().message);
    x.renderer = std::move(*renderer);
    if (auto s = x.renderer->set_content(x.fitted.content); !s) throw std::runtime_error(s.error().message);
    return x;
  }();
  return f;
}

cv::Mat draw(const render::MorphWeights& weights) {
  Fixture& f = fixture();
  render::SceneState scene;
  scene.weights = weights;
  if (auto s = render::draw_scene(*f.renderer, scene); !s) throw std::runtime_error(s.error().message);
  cv::Mat small;
  cv::resize(*f.renderer->read_back(), small, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
  return small;
}

// The quarter-size image's box around the fitted skin within a face-coordinate box.
cv::Rect face_box(double x0, double x1, double y0, double y1) {
  Fixture& f = fixture();
  const render::FaceLayout& L = render::default_face_layout();
  const render::ContentPart& skin = f.fitted.content.parts.front();
  cv::Rect2d box;
  bool any = false;
  for (size_t i = 0; i < skin.positions.size(); ++i) {
    const double x = L.x_min + skin.uvs[i].x() * (L.x_max - L.x_min), y = L.y_max - skin.uvs[i].y() * (L.y_max - L.y_min);
    if (x < x0 || x > x1 || y < y0 || y > y1) continue;
    const auto px = f.projector.model.project(f.projector.projector_from_gfx3 * skin.positions[i].cast<double>());
    if (!px) continue;
    const cv::Rect2d r(px->x() / 4, px->y() / 4, 1, 1);
    box = any ? (box | r) : r;
    any = true;
  }
  return cv::Rect(box) & cv::Rect(0, 0, 480, 270);
}

TEST(PatientFace, PalsyTwoOnTheLeftChangesTheLeftLowerFaceAndSparesTheForehead) {
  Patient patient({}, fixture().fitted.content, nullptr, nullptr, nullptr);
  const cv::Mat normal = draw(patient.weights(0));
  Findings f;
  f.mode = Mode::neurological;
  f.affected = Side::left;
  f.facial_palsy = 2;
  ASSERT_TRUE(patient.set_findings(f, kS));
  const cv::Mat palsy = draw(patient.weights(3 * kS));  // the blend is over
  testing::expect_matches_golden(testing::source_dir() / "tests/patient/golden/normal.png", normal);
  testing::expect_matches_golden(testing::source_dir() / "tests/patient/golden/palsy2_left.png", palsy);
  const render::FaceLayout& L = render::default_face_layout();
  const cv::Rect left_lower = face_box(5, 60, L.mouth_y - 30, L.mouth_y + 15), right_lower = face_box(-60, -5, L.mouth_y - 30, L.mouth_y + 15);
  const cv::Rect forehead = face_box(-60, 60, 25, 70);
  ASSERT_GT(left_lower.area(), 100);
  EXPECT_GT(testing::mean_difference(palsy, normal, left_lower), 2.0);
  EXPECT_GT(testing::mean_difference(palsy, normal, left_lower), 3 * testing::mean_difference(palsy, normal, right_lower));
  EXPECT_LT(testing::mean_difference(palsy, normal, forehead), 0.05);  // a central palsy spares the forehead
}

}  // namespace
}  // namespace touchshell::patient
