#include "calibrated_patient.h"

#include <fmt/format.h>

#include "touchshell/core/mesh_io.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/render/gltf_content.h"

namespace touchshell::cli {

namespace {
constexpr Nanoseconds kMs = 1'000'000, kFrame = 16'666'667;
}  // namespace

Result<CalibratedPatient> load_calibrated_patient(const Board& board, const std::filesystem::path& dir, const std::string& content_file) {
  auto projector = calib::read_projector(dir / "calibration.json");
  if (!projector) return make_error(projector.error().message + " (run touchshell calibrate first)");
  auto surface = read_mesh(dir / "surface.ply");
  if (!surface) return surface.error();
  auto content = render::load_head_content(content_file);
  if (!content) return content.error();
  auto fitted = render::fit_to_surface(*content, *surface, render::face_frame_from_projector(projector->projector_from_gfx3));
  if (!fitted) return fitted.error();
  auto locator = patient::FaceLocator::create(fitted->content);
  if (!locator) return locator.error();
  auto lut = LookupTable::load(dir / "lut.bin", {board.name, static_cast<int>(board.cameras.size())});
  if (!lut) return lut.error();
  auto baked = patient::with_regions(*lut, *locator);
  if (!baked) return baked.error();
  return CalibratedPatient{std::move(*projector), std::move(*fitted), std::make_unique<patient::FaceLocator>(std::move(*locator)),
                           std::make_shared<const LookupTable>(std::move(*baked))};
}

Result<std::unique_ptr<SimTouches>> SimTouches::create(const Board& board, std::shared_ptr<const LookupTable> lut) {
  std::unique_ptr<SimTouches> t(new SimTouches);
  auto rig = sim::Rig::create(board, t->clock_);
  if (!rig) return rig.error();
  t->rig_ = std::move(*rig);
  auto engine = sense::SensingEngine::create(std::move(lut), {});
  if (!engine) return engine.error();
  t->engine_.emplace(std::move(*engine));
  // Sensing's background: in IR, the projector dark, nobody touching.
  if (auto s = set_ir_mode(t->rig_->gpio_lines(), true); !s) return s.error();
  if (auto s = t->rig_->set_scenario(sim::Scenario{}, t->clock_.now()); !s) return s.error();
  t->clock_.sleep_until(t->clock_.now() + 200 * kMs);
  std::vector<std::vector<cv::Mat>> background(t->rig_->camera_count());
  for (int k = 0; k < sense::SensingOptions{}.background_frames; ++k) {
    const auto set = sim::render_frame_set(*t->rig_, t->clock_.now() + k * kFrame, t->sequence_++);
    for (size_t c = 0; c < set.size(); ++c) background[c].push_back(set[c]);
  }
  if (auto s = t->engine_->learn_background(background); !s) return s.error();
  return t;
}

Result<std::vector<sense::TouchEvent>> SimTouches::fingers_down(const std::vector<std::pair<Eigen::Vector2d, double>>& fingers, uint64_t seed,
                                                                cv::Mat* first_camera) {
  sim::Scenario s;
  s.seed = seed;
  double last_start = 0;
  for (const auto& [pro2, start_s] : fingers) {
    const double at = 0.1 + start_s;  // after the first frames, so that each contact is seen as it begins
    s.actors.push_back({"finger", sim::ActorKind::finger, false, {{at, sim::Pro2Target{pro2}, 0.0}, {at + 10.0, std::nullopt, std::nullopt}}});
    last_start = std::max(last_start, start_s);
  }
  const Nanoseconds t0 = clock_.now();
  if (auto st = rig_->set_scenario(s, t0); !st) return st.error();
  engine_->reset_tracking();
  std::vector<sense::TouchEvent> downs;
  const Nanoseconds end = t0 + 100 * kMs + static_cast<Nanoseconds>(last_start * 1e9) + 4 * kFrame;
  for (Nanoseconds t = t0 + kFrame; t < end; t += kFrame) {
    const auto set = sim::render_frame_set(*rig_, t, sequence_++);
    auto r = engine_->process(set, t);
    if (!r) return r.error();
    for (auto e : r->events) {
      if (e.phase != sense::TouchPhase::down) continue;
      if (downs.empty() && first_camera != nullptr) *first_camera = set[0];
      e.timestamp -= t0 + 100 * kMs;  // from the first finger's contact
      downs.push_back(e);
    }
  }
  clock_.sleep_until(clock_.now() + 400 * kMs);  // the fingers stay down: a picture may show them
  return downs;
}

std::optional<Eigen::Vector2d> deepest_pixel(const CalibratedPatient& p, patient::Region region, std::optional<int> side, double from_midline_mm,
                                             int step) {
  std::optional<Eigen::Vector2d> best;
  double deepest = 0;
  const ImageSize size = p.lut->projector_size();
  for (int y = step / 2; y < size.height; y += step) {
    for (int x = step / 2; x < size.width; x += step) {
      const auto s = p.lut->projector(x, y);
      if (!s || static_cast<patient::Region>(s->region) != region) continue;
      int seen = 0;
      for (const auto& cam : s->cam2) seen += cam.has_value();
      const auto f = p.locator->face_point(s->gfx3);
      if (seen < 2 || !f || (side && patient::side_at_face(f->x(), from_midline_mm) != *side)) continue;
      const double depth = patient::depth_inside_region(f->x(), f->y(), 12);
      if (depth > deepest) deepest = depth, best = Eigen::Vector2d(x, y);
    }
  }
  return best;
}

}  // namespace touchshell::cli
