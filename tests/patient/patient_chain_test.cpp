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

// Every `step`-th projector pixel from `first` whose surface point two cameras or more see,
// with its face coordinates on the fitted face.
template <typename Visit>
void for_each_seen_pixel(int first, int step, const Visit& visit) {
  Chain& c = chain();
  const ImageSize p = c.lut->projector_size();
  for (int y = first; y < p.height; y += step) {
    for (int x = first; x < p.width; x += step) {
      const auto s = c.lut->projector(x, y);
      if (!s) continue;
      int seen = 0;
      for (const auto& cam : s->cam2) seen += cam.has_value();
      const auto f = c.locator->face_point(s->gfx3);
      if (seen >= 2 && f) visit(Eigen::Vector2d(x, y), *f);
    }
  }
}

// Projector pixels whose surface point lies at least 5 mm inside a region of the fitted face,
// up to `per_region` of each region, spread over it.
std::map<Region, std::vector<Eigen::Vector2d>> targets(int per_region) {
  std::map<Region, std::vector<Eigen::Vector2d>> all;
  for_each_seen_pixel(8, 24, [&](const Eigen::Vector2d& pro2, const Eigen::Vector2d& f) {
    if (depth_inside_region(f.x(), f.y(), 5) < 5) return;
    const Region r = region_at_face(f.x(), f.y());
    if (r != Region::none) all[r].push_back(pro2);
  });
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
      patient.tick(patient_time + 500 * kMs);  // the stimulus closes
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

// The projector pixel deepest inside `region` on one side of the face (+1 the patient's
// left, -1 the right), at least 8 mm from the midline and seen by two cameras.
std::optional<Eigen::Vector2d> target_on(Region region, int side) {
  std::optional<Eigen::Vector2d> best;
  double deepest = 0;
  for_each_seen_pixel(4, 8, [&](const Eigen::Vector2d& pro2, const Eigen::Vector2d& f) {
    if (region_at_face(f.x(), f.y()) != region || side_at_face(f.x(), 8) != side) return;
    const double depth = depth_inside_region(f.x(), f.y(), 6);
    if (depth > deepest) deepest = depth, best = pro2;
  });
  return best;
}

// Fingers put down through the chain, each `start_s` after the first, and the touch downs
// sensing reports for them, in the order it reports them.
std::vector<sense::TouchEvent> fingers_down(const std::vector<std::pair<Eigen::Vector2d, double>>& fingers, uint64_t seed) {
  Chain& c = chain();
  sim::Scenario s;
  s.seed = seed;
  for (const auto& [pro2, start_s] : fingers) {
    const double at = 0.1 + start_s;  // the first after the frames have begun
    s.actors.push_back({"finger", sim::ActorKind::finger, false, {{at, sim::Pro2Target{pro2}, 0.0}, {at + 10.0, std::nullopt, std::nullopt}}});
  }
  const Nanoseconds t0 = c.clock.now();
  if (!c.rig->set_scenario(s, t0)) throw std::runtime_error("scenario");
  c.engine->reset_tracking();
  std::vector<sense::TouchEvent> downs;
  double last_start = 0;
  for (const auto& f : fingers) last_start = std::max(last_start, f.second);
  for (Nanoseconds t = t0 + kFrame; t < t0 + 100 * kMs + static_cast<Nanoseconds>(last_start * 1e9) + 4 * kFrame; t += kFrame) {
    auto r = c.engine->process(sim::render_frame_set(*c.rig, t, c.sequence++), t);
    if (!r) throw std::runtime_error(r.error().message);
    for (auto e : r->events) {
      if (e.phase != sense::TouchPhase::down) continue;
      e.timestamp -= t0;  // from the scenario's start
      downs.push_back(e);
    }
  }
  c.clock.sleep_until(c.clock.now() + 400 * kMs);
  return downs;
}

// The touched events of a patient with these findings given these touch downs, each set of
// downs `apart` from the one before, with every stimulus closed.
std::vector<PatientEvent> answers(const Findings& findings, const std::vector<std::vector<sense::TouchEvent>>& stimuli, std::vector<PatientEvent>* said = nullptr) {
  Chain& c = chain();
  EventBus<PatientEvent> bus;
  std::vector<PatientEvent> touched;
  bus.subscribe([&](const PatientEvent& e) {
    if (e.kind == PatientEvent::Kind::touched) touched.push_back(e);
    if (e.kind == PatientEvent::Kind::response_started && said != nullptr) said->push_back(e);
  });
  Patient patient({}, c.fitted.content, nullptr, nullptr, &bus);
  if (!patient.set_findings(findings, 0)) throw std::runtime_error("findings");
  Nanoseconds base = 0;
  for (const auto& downs : stimuli) {
    base += 10'000'000'000;  // far apart, so no answer is held back as a repeat
    for (const auto& e : downs) patient.touch({e.id, TouchPhase::down, base + e.timestamp, e.gfx3, static_cast<Region>(e.region)});
    patient.tick(base + 2'000'000'000);
  }
  return touched;
}

TEST(PatientChain, SensoryLossFollowsTheSideOfTheFaceOnTheForeheadLipAndChinAndTheLogSaysWhy) {
  // Left, then right, of each midline region, sensed once and answered under each finding.
  std::vector<std::vector<sense::TouchEvent>> stimuli;
  std::vector<int> sides;
  uint64_t seed = 71;
  for (Region r : {Region::forehead, Region::lip_upper, Region::chin}) {
    for (int side : {1, -1}) {
      const auto pro2 = target_on(r, side);
      ASSERT_TRUE(pro2) << region_id(r) << " side " << side;
      auto downs = fingers_down({{*pro2, 0.0}}, seed++);
      ASSERT_EQ(downs.size(), 1u) << region_id(r) << " side " << side;
      ASSERT_EQ(static_cast<Region>(downs[0].region), r);
      stimuli.push_back(std::move(downs));
      sides.push_back(side);
    }
  }
  const PatientLines lines = default_lines();
  for (int sensory : {0, 1, 2}) {
    SCOPED_TRACE(sensory);
    Findings f;
    f.mode = Mode::neurological;
    f.affected = Side::left;
    f.sensory = sensory;
    const auto touched = answers(f, stimuli);
    ASSERT_EQ(touched.size(), stimuli.size());
    for (size_t i = 0; i < touched.size(); ++i) {
      SCOPED_TRACE(region_id(touched[i].region));
      EXPECT_EQ(touched[i].side, sides[i]);
      const bool affected = sides[i] > 0 && sensory > 0;
      EXPECT_EQ(touched[i].reason, !affected ? "named" : sensory == 1 ? "dull" : "no_sensation");
      EXPECT_EQ(touched[i].text, !affected ? lines.touched.at(touched[i].region) : sensory == 1 ? lines.dull : "");
    }
  }
}

TEST(PatientChain, BothCheeksTouchedWithin300MsAreOneStimulusAndExtinctionNamesOnlyTheGoodSide) {
  const auto left = target_on(Region::cheek_left, 1), right = target_on(Region::cheek_right, -1);
  ASSERT_TRUE(left && right);
  const auto downs = fingers_down({{*left, 0.0}, {*right, 0.15}}, 81);
  ASSERT_EQ(downs.size(), 2u);
  EXPECT_NEAR(static_cast<double>(downs[1].timestamp - downs[0].timestamp) / 1e9, 0.15, 0.04);
  Findings healthy;
  std::vector<PatientEvent> said;
  auto touched = answers(healthy, {downs}, &said);
  ASSERT_EQ(touched.size(), 2u);
  EXPECT_EQ(touched[0].stimulus, touched[1].stimulus);  // one stimulus in the log
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].text, "You're touching both my cheeks.");
  Findings extinction;
  extinction.mode = Mode::neurological;
  extinction.affected = Side::left;
  extinction.extinction = 1;
  said.clear();
  touched = answers(extinction, {downs}, &said);
  ASSERT_EQ(touched.size(), 2u);
  EXPECT_EQ(touched[0].region, Region::cheek_left);
  EXPECT_EQ(touched[0].reason, "extinguished");
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0].text, "You're touching my right cheek.");
}

}  // namespace
}  // namespace touchshell::patient
