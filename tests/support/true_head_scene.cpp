#include "true_head_scene.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/render/scene.h"
#include "touchshell/sim/rig.h"

namespace touchshell::testing {

TrueHeadScene& true_head_scene() {
  static TrueHeadScene f = [] {
    TrueHeadScene x;
    auto context = render::GlContext::create_offscreen();
    if (!context) throw std::runtime_error(context.error().message);
    x.context = std::move(*context);
    auto board = load_board(source_dir() / "board/sim");
    if (!board) throw std::runtime_error(board.error().message);
    SteppedClock clock;
    auto rig = sim::Rig::create(*board, clock);
    if (!rig) throw std::runtime_error(rig.error().message);
    const sim::Truth& truth = (*rig)->truth();
    x.projector.model = truth.projector().model;
    x.projector.projector_from_gfx3 = truth.projector().projector_from_rig * truth.gfx3_from_rig().inverse();
    const TriangleMesh shell = transformed(truth.surface_rig(), 1.0, truth.gfx3_from_rig());
    auto fitted = render::fit_to_surface(render::generate_default_head(), shell, render::face_frame_from_projector(x.projector.projector_from_gfx3));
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

cv::Mat draw_face_quarter(const render::MorphWeights& weights) {
  TrueHeadScene& f = true_head_scene();
  render::SceneState scene;
  scene.weights = weights;
  if (auto s = render::draw_scene(*f.renderer, scene); !s) throw std::runtime_error(s.error().message);
  auto image = f.renderer->read_back();
  if (!image) throw std::runtime_error(image.error().message);
  cv::Mat small;
  cv::resize(*image, small, cv::Size(), 0.25, 0.25, cv::INTER_AREA);
  return small;
}

cv::Rect face_box_quarter(double x0, double x1, double y0, double y1) {
  TrueHeadScene& f = true_head_scene();
  const render::FaceLayout& L = render::default_face_layout();
  const ImageSize size = f.projector.model.size();
  for (const render::ContentPart& p : f.fitted.content.parts) {
    if (p.name != render::kSkinPart) continue;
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
    if (any) return cv::Rect(box) & cv::Rect(0, 0, size.width / 4, size.height / 4);
  }
  return {};
}

}  // namespace touchshell::testing
