// The whole chain on the simulated rig: sim IR frames -> sensing (which sees only the frames
// and the lookup table) -> the region from the table's region channel -> the patient's
// answer. The table is the rig's true one with the regions baked in from the default head
// fitted to the true shell; the calibrated chain is the same code with the calibration's.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <thread>

#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/patient/patient.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/sense/engine.h"
#include "touchshell/sim/rig.h"

namespace touchshell::patient {
namespace {

constexpr Nanoseconds kMs = 1'000'000, kFrame = 16'666'667;


struct Chain {
  SteppedClock clock;
  std::unique_ptr<sim::Rig> rig;
  render::FittedHead fitted;
  std::unique_ptr<FaceLocator> locator;
  std::shared_ptr<const LookupTable> lut;
  std::optional<sense::SensingEngine> engine;
  uint64_t sequence = 1;
};

Chain& chain() {
  // On the heap and never freed: the rig keeps a reference to the clock beside it.
  static Chain* c = [] {
    auto* x = new Chain;
    auto board = load_board(testing::source_dir() / "board/sim");
    if (!board) throw std::runtime_error(board.error().message);
    auto rig = sim::Rig::create(*board, x->clock);
    if (!rig) throw std::runtime_error(rig.error().message);
    x->rig = std::move(*rig);
    const sim::Truth& truth = x->rig->truth();
    const Rigid3d projector_from_gfx3 = truth.projector().projector_from_rig * truth.gfx3_from_rig().inverse();
    auto fitted = render::fit_to_surface(render::generate_default_head(), transformed(truth.surface_rig(), 1.0, truth.gfx3_from_rig()),
                                         render::face_frame_from_projector(projector_from_gfx3));
    if (!fitted) throw std::runtime_error(fitted.error().message);
    x->fitted = std::move(*fitted);
    auto locator = FaceLocator::create(x->fitted.content);
    if (!locator) throw std::runtime_error(locator.error().message);
    x->locator = std::make_unique<FaceLocator>(std::move(*locator));
    auto lut = eval::true_lookup_table(truth, board->name);
    if (!lut) throw std::runtime_error(lut.error().message);
    auto baked = with_regions(*lut, *x->locator);
    if (!baked) throw std::runtime_error(baked.error().message);
    x->lut = std::make_shared<const LookupTable>(std::move(*baked));
    auto engine = sense::SensingEngine::create(x->lut, {});
    if (!engine) throw std::runtime_error(engine.error().message);
    x->engine.emplace(std::move(*engine));
    if (!set_ir_mode(x->rig->gpio_lines(), true)) throw std::runtime_error("IR mode");
    const cv::Mat dark(x->lut->projector_size().height, x->lut->projector_size().width, CV_8UC1, cv::Scalar(0));
    if (!x->rig->projector().show(dark)) throw std::runtime_error("projector");
    if (!x->rig->set_scenario(sim::Scenario{}, x->clock.now())) throw std::runtime_error("scenario");
    x->clock.sleep_until(x->clock.now() + 200 * kMs);
    std::vector<std::vector<cv::Mat>> frames(x->rig->camera_count());
    for (int k = 0; k < sense::SensingOptions{}.background_frames; ++k) {
      const auto set = sim::render_frame_set(*x->rig, x->clock.now() + k * kFrame, x->sequence++);
      for (size_t cam = 0; cam < set.size(); ++cam) frames[cam].push_back(set[cam]);
    }
    if (auto s = x->engine->learn_background(frames); !s) throw std::runtime_error(s.error().message);
    return x;
  }();
  return *c;
}

// A finger put down on the surface point a projector pixel lights; the touch-down events
// sensing reports for it, and the finger's true contact point.
struct Felt {
  std::vector<sense::TouchEvent> downs;
  Eigen::Vector3d truth_gfx3;
};
std::optional<Felt> touch_at(const Eigen::Vector2d& pro2, uint64_t seed) {
  Chain& c = chain();
  sim::Scenario s;
  s.seed = seed;
  s.actors.push_back({"finger", sim::ActorKind::finger, false, {{0.0, sim::Pro2Target{pro2}, 0.0}, {10.0, std::nullopt, std::nullopt}}});
  const Nanoseconds t0 = c.clock.now();
  if (!c.rig->set_scenario(s, t0)) return std::nullopt;
  c.engine->reset_tracking();
  Felt felt;
  for (int k = 0; k < 2; ++k) {
    const Nanoseconds t = t0 + 100 * kMs + k * kFrame;
    auto r = c.engine->process(sim::render_frame_set(*c.rig, t, c.sequence++), t);
    if (!r) throw std::runtime_error(r.error().message);
    for (const auto& e : r->events) {
      if (e.phase == sense::TouchPhase::down) felt.downs.push_back(e);
    }
  }
  felt.truth_gfx3 = c.rig->truth().actors_at(t0 + 100 * kMs).at(0).contact_gfx3;
  c.clock.sleep_until(t0 + 400 * kMs);
  return felt;
}

// Projector pixels whose surface point lies at least 5 mm inside a region of the fitted face,
// up to `per_region` of each region, spread over it.
std::map<Region, std::vector<Eigen::Vector2d>> targets(int per_region) {
  Chain& c = chain();
  std::map<Region, std::vector<Eigen::Vector2d>> all;
  const ImageSize p = c.lut->projector_size();
  for (int y = 8; y < p.height; y += 24) {
    for (int x = 8; x < p.width; x += 24) {
      const auto s = c.lut->projector(x, y);
      if (!s) continue;
      int seen = 0;
      for (const auto& cam : s->cam2) seen += cam.has_value();
      if (seen < 2) continue;
      const auto f = c.locator->face_point(s->gfx3);
      if (!f || depth_inside_region(f->x(), f->y(), 5) < 5) continue;
      const Region r = region_at_face(f->x(), f->y());
      if (r != Region::none) all[r].emplace_back(x, y);
    }
  }
  std::map<Region, std::vector<Eigen::Vector2d>> picked;
  for (auto& [r, v] : all) {
    const size_t step = std::max<size_t>(1, v.size() / static_cast<size_t>(per_region));
    for (size_t i = 0; i < v.size() && picked[r].size() < static_cast<size_t>(per_region); i += step) picked[r].push_back(v[i]);
  }
  return picked;
}

TEST(PatientChain, EveryRegionAnswersWithItsLineAndTheRegionIsRightForTouchesWellInside) {
  Chain& c = chain();
  const auto by_region = targets(12);
  // Every region the default head has, the ears aside, is on the shell and reachable.
  for (Region r : {Region::forehead, Region::chin, Region::eye_left, Region::eye_right, Region::cheek_left, Region::cheek_right, Region::nose,
                   Region::lip_upper, Region::lip_lower}) {
    EXPECT_TRUE(by_region.count(r) && !by_region.at(r).empty()) << region_id(r);
  }
  EventBus<PatientEvent> bus;
  std::vector<PatientEvent> events;
  bus.subscribe([&](const PatientEvent& e) { events.push_back(e); });
  Patient patient({}, c.fitted.content, nullptr, nullptr, &bus);
  const PatientLines lines = default_lines();
  int touches = 0, right = 0, felt = 0;
  Nanoseconds patient_time = 0;
  std::map<Region, bool> answered;
  uint64_t seed = 11;
  for (const auto& [region, pixels] : by_region) {
    for (const Eigen::Vector2d& pro2 : pixels) {
      const auto f = touch_at(pro2, seed++);
      if (!f) continue;
      // The truth: the region of where the finger really is, on the same fitted face.
      const Region truth_region = c.locator->region(f->truth_gfx3.cast<float>());
      ++touches;
      if (f->downs.empty()) continue;
      ++felt;
      const auto& e = f->downs.front();
      const Region sensed = static_cast<Region>(e.region);
      right += sensed == truth_region;
      patient_time += 10'000'000'000;  // far apart, so no answer is held back as a repeat
      events.clear();
      patient.touch({e.id, TouchPhase::down, patient_time, e.gfx3, sensed});
      ASSERT_FALSE(events.empty());
      if (sensed == truth_region && events.front().reason == "named") {
        EXPECT_EQ(events.front().text, lines.touched.at(truth_region));
        answered[truth_region] = true;
      }
    }
  }
  std::printf("chain: %d touches well inside a region, %d felt, %d in the right region\n", touches, felt, right);
  ASSERT_GT(touches, 80);
  // Every one, as the README says (88 of 88 today): a touch lost or put in the wrong region
  // is a regression.
  EXPECT_EQ(felt, touches);
  EXPECT_EQ(right, felt);
  for (const auto& [region, pixels] : by_region) EXPECT_TRUE(answered[region]) << region_id(region) << " never answered with its line";
}

TEST(PatientChain, WithSensoryLossOnTheLeftTheLeftCheekCannotFeelAndTheRightIsNamed) {
  Chain& c = chain();
  const auto by_region = targets(3);
  ASSERT_TRUE(by_region.count(Region::cheek_left) && by_region.count(Region::cheek_right));
  for (Mode mode : {Mode::neurological, Mode::normal}) {
    EventBus<PatientEvent> bus;
    std::vector<PatientEvent> touched;
    bus.subscribe([&](const PatientEvent& e) {
      if (e.kind == PatientEvent::Kind::touched) touched.push_back(e);
    });
    Patient patient({}, c.fitted.content, nullptr, nullptr, &bus);
    Findings findings;
    findings.mode = mode;
    findings.affected = Side::left;
    findings.sensory = 1;
    ASSERT_TRUE(patient.set_findings(findings, 0));
    Nanoseconds t = 0;
    for (Region r : {Region::cheek_left, Region::cheek_right}) {
      const auto f = touch_at(by_region.at(r).front(), 99 + static_cast<uint64_t>(r));
      ASSERT_TRUE(f && !f->downs.empty()) << region_id(r);
      t += 10'000'000'000;
      patient.touch({f->downs[0].id, TouchPhase::down, t, f->downs[0].gfx3, static_cast<Region>(f->downs[0].region)});
    }
    ASSERT_EQ(touched.size(), 2u);
    if (mode == Mode::neurological) {
      EXPECT_EQ(touched[0].text, "I can't really feel that.");
    } else {
      EXPECT_EQ(touched[0].text, "You're touching my left cheek.");
    }
    EXPECT_EQ(touched[1].text, "You're touching my right cheek.");
  }
}

}  // namespace
}  // namespace touchshell::patient
