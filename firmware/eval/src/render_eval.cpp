#include "touchshell/eval/render_eval.h"

#include <opencv2/imgproc.hpp>

#include "touchshell/devices/ir_mode.h"

namespace touchshell::eval {
namespace {

// The brightness-weighted centroid of a CV_32F image in a window around `near`, above `floor`.
std::optional<Eigen::Vector2d> centroid(const cv::Mat& image, const Eigen::Vector2d& near, int half, double floor) {
  double sum = 0, sx = 0, sy = 0;
  for (int y = static_cast<int>(near.y()) - half; y <= static_cast<int>(near.y()) + half; ++y) {
    for (int x = static_cast<int>(near.x()) - half; x <= static_cast<int>(near.x()) + half; ++x) {
      if (x < 0 || y < 0 || x >= image.cols || y >= image.rows) continue;
      const double v = image.at<float>(y, x) - floor;
      if (v <= 0) continue;
      sum += v, sx += v * x, sy += v * y;
    }
  }
  if (!(sum > 0)) return std::nullopt;
  return Eigen::Vector2d(sx / sum, sy / sum);
}

}  // namespace

Result<DotErrors> render_dot_errors(sim::Rig& rig, const LookupTable& lut, const render::VirtualProjector& projector) {
  if (static_cast<size_t>(lut.camera_count()) != rig.camera_count()) return make_error("eval render: the table and the rig differ in cameras");
  if (auto s = set_ir_mode(rig.gpio_lines(), false); !s) return s.error();  // the cameras see the projector
  auto renderer = render::ProjectorRenderer::create(projector);
  if (!renderer) return renderer.error();
  // Surface points from the table, on a coarse projector grid, 110 px apart: dots far enough
  // apart for each camera to tell them apart.
  std::vector<Eigen::Vector3f> points;
  std::vector<ProjectorSample> samples;
  std::vector<uint32_t> clear_view;  // per sample: the cameras that see the dot whole
  const ImageSize p = lut.projector_size();
  for (int y = 55; y < p.height; y += 110) {
    for (int x = 55; x < p.width; x += 110) {
      const auto s = lut.projector(x, y);
      if (!s) continue;
      // A dot on an occluding contour or the shell's edge is seen cut: its centroid moves.
      // A camera counts for it when the table has the points 10 px around it, seen by that
      // camera without a jump.
      uint32_t cameras = 0;
      for (int c = 0; c < lut.camera_count(); ++c) {
        if (!s->cam2[static_cast<size_t>(c)]) continue;
        bool whole = true;
        for (const auto& [dx, dy] : {std::pair{10, 0}, {-10, 0}, {0, 10}, {0, -10}}) {
          const auto n = lut.projector(x + dx, y + dy);
          whole = whole && n && n->cam2[static_cast<size_t>(c)] &&
                  (*n->cam2[static_cast<size_t>(c)] - *s->cam2[static_cast<size_t>(c)]).norm() < 10;
        }
        if (whole) cameras |= 1u << c;
      }
      points.push_back(s->gfx3);
      samples.push_back(*s);
      clear_view.push_back(cameras);
    }
  }
  if (points.empty()) return make_error("eval render: the table covers no projector pixel");
  for (const Status& s : {(*renderer)->clear(), (*renderer)->draw_dots(points, 9, cv::Scalar(255, 255, 255))}) {
    if (!s) return s.error();
  }
  auto drawn = (*renderer)->read_back();
  if (!drawn) return drawn.error();
  cv::Mat dots;
  cv::cvtColor(*drawn, dots, cv::COLOR_BGR2GRAY);
  const cv::Mat black(dots.size(), CV_8UC1, cv::Scalar(0));
  Clock& clock = rig.clock();
  auto frames_showing = [&](const cv::Mat& image, uint64_t sequence) -> Result<std::vector<cv::Mat>> {
    if (auto s = rig.projector().show(image); !s) return s.error();
    clock.sleep_until(clock.now() + 200'000'000);  // past the projector's latency
    std::vector<cv::Mat> frames;
    for (size_t c = 0; c < rig.camera_count(); ++c) {
      cv::Mat f;
      rig.render(c, clock.now(), sequence).convertTo(f, CV_32F);
      frames.push_back(f);
    }
    return frames;
  };
  auto dark = frames_showing(black, 1);
  if (!dark) return dark.error();
  auto lit = frames_showing(dots, 2);
  if (!lit) return lit.error();
  if (auto s = rig.projector().show(black); !s) return s.error();
  DotErrors out;
  out.dots = static_cast<int>(points.size());
  for (size_t c = 0; c < lit->size(); ++c) {
    const cv::Mat diff = (*lit)[c] - (*dark)[c];
    for (size_t i = 0; i < samples.size(); ++i) {
      if (!(clear_view[i] & (1u << c))) continue;
      const Eigen::Vector2d expected = samples[i].cam2[c]->cast<double>();
      // 15 DN above the dark frame: a dot seen at a grazing angle is too faint to count.
      if (const auto seen = centroid(diff, expected, 5, 15)) out.px.push_back((*seen - expected).norm());
    }
  }
  return out;
}

}  // namespace touchshell::eval
