#include "touchshell/eval/touch_eval.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <map>
#include <numbers>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>
#include <thread>

#include "touchshell/devices/clock.h"
#include "touchshell/sense/pipeline.h"

namespace touchshell::eval {
namespace {

using nlohmann::json;
constexpr Nanoseconds kMs = 1'000'000;
constexpr Nanoseconds kFrame = 16'666'667;  // 60 Hz
constexpr double kMatchMm = 10;             // a detection farther than this from the finger is not it
constexpr int kEdgeMarginPx = 40;           // targets keep this far (about 6 mm) inside the table's cover
constexpr float kFingertipSpacingMm = 15;   // the least distance between two fingertips of a hand

// Camera frames at time t, one thread per camera (the rig's render is const and thread-safe).

int cameras_seeing(const ProjectorSample& s) {
  return static_cast<int>(std::count_if(s.cam2.begin(), s.cam2.end(), [](const auto& c) { return c.has_value(); }));
}

// A projector pixel where a finger can be put and seen: the table covers it and its
// surroundings, with at least two cameras.
bool touchable(const LookupTable& lut, int x, int y) {
  for (const auto& [dx, dy] : {std::pair{0, 0}, {kEdgeMarginPx, 0}, {-kEdgeMarginPx, 0}, {0, kEdgeMarginPx}, {0, -kEdgeMarginPx}}) {
    const auto s = lut.projector(x + dx, y + dy);
    if (!s || cameras_seeing(*s) < 2) return false;
  }
  return true;
}

std::vector<Eigen::Vector2d> grid_targets(const LookupTable& lut, int wanted) {
  const ImageSize p = lut.projector_size();
  long covered = 0;  // touchable pixels, counted every 8 px
  for (int y = 0; y < p.height; y += 8) {
    for (int x = 0; x < p.width; x += 8) covered += touchable(lut, x, y);
  }
  int step = std::max(4, static_cast<int>(std::sqrt(static_cast<double>(covered) * 64 / std::max(1, wanted))));
  std::vector<Eigen::Vector2d> targets;
  for (; step >= 4; --step) {
    targets.clear();
    for (int y = step / 2; y < p.height; y += step) {
      for (int x = step / 2; x < p.width; x += step) {
        if (touchable(lut, x, y)) targets.emplace_back(x, y);
      }
    }
    if (static_cast<int>(targets.size()) >= wanted) break;
  }
  return targets;
}

sim::Scenario one_actor(sim::ActorKind kind, sim::Target at, double height_mm, uint64_t seed) {
  sim::Scenario s;
  s.seed = seed;
  s.actors.push_back({"actor", kind, false, {{0.0, at, height_mm}, {10.0, std::nullopt, std::nullopt}}});
  return s;
}

// The accepted touch nearest to a point, within kMatchMm.
const sense::Touch* nearest_touch(const std::vector<sense::Touch>& touches, const Eigen::Vector3d& gfx3) {
  const sense::Touch* best = nullptr;
  double best_d = kMatchMm;
  for (const auto& t : touches) {
    const double d = (t.gfx3.cast<double>() - gfx3).norm();
    if (d <= best_d) best_d = d, best = &t;
  }
  return best;
}

cv::Scalar turbo(double fraction) {
  static const cv::Mat lut = [] {
    cv::Mat ramp(1, 256, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<uint8_t>(i) = static_cast<uint8_t>(i);
    cv::Mat colours;
    cv::applyColorMap(ramp, colours, cv::COLORMAP_TURBO);
    return colours;
  }();
  const auto v = lut.at<cv::Vec3b>(std::clamp(static_cast<int>(fraction * 255), 0, 255));
  return {static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2])};
}

}  // namespace

json error_summary(std::vector<double> errors) {
  json j;
  j["samples"] = errors.size();
  if (errors.empty()) return j;
  std::sort(errors.begin(), errors.end());
  auto mean_sd = [](const std::vector<double>& v, size_t n) {
    double m = 0, s = 0;
    for (size_t i = 0; i < n; ++i) m += v[i];
    m /= static_cast<double>(n);
    for (size_t i = 0; i < n; ++i) s += (v[i] - m) * (v[i] - m);
    return std::pair{m, n > 1 ? std::sqrt(s / static_cast<double>(n - 1)) : 0.0};
  };
  const auto [mean, sd] = mean_sd(errors, errors.size());
  const size_t kept = std::max<size_t>(1, static_cast<size_t>(std::floor(0.9 * static_cast<double>(errors.size()))));
  const auto [mean_trim, sd_trim] = mean_sd(errors, kept);
  j["mean"] = mean;
  j["sd"] = sd;
  j["p95"] = errors[std::min(errors.size() - 1, static_cast<size_t>(std::ceil(0.95 * static_cast<double>(errors.size()))) - 1)];
  j["mean_trim90"] = mean_trim;
  j["sd_trim90"] = sd_trim;
  j["min"] = errors.front();
  j["max"] = errors.back();
  return j;
}

cv::Mat target_image(ImageSize projector, const Eigen::Vector2d& pro2) {
  cv::Mat image(projector.height, projector.width, CV_8UC1, cv::Scalar(0));
  const cv::Point c(static_cast<int>(std::lround(pro2.x() * 16)), static_cast<int>(std::lround(pro2.y() * 16)));
  for (int r : {12, 24, 36}) cv::circle(image, c, r * 16, cv::Scalar(255), 3, cv::LINE_AA, 4);
  cv::line(image, c - cv::Point(48 * 16, 0), c + cv::Point(48 * 16, 0), cv::Scalar(255), 3, cv::LINE_AA, 4);
  cv::line(image, c - cv::Point(0, 48 * 16), c + cv::Point(0, 48 * 16), cv::Scalar(255), 3, cv::LINE_AA, 4);
  return image;
}

Result<TouchEvalResult> evaluate_touch(sim::Rig& rig, std::shared_ptr<const LookupTable> lut, const TouchEvalOptions& options,
                                       const Progress& progress) {
  if (options.targets < 1 || options.hover_spots < 1 || options.drag_trials < 0 || !(options.aim_noise_mm >= 0)) {
    return make_error("eval touch: targets and hover spots must be at least 1, trials and aim noise at least 0");
  }
  if (static_cast<size_t>(lut->camera_count()) != rig.camera_count()) {
    return make_error(fmt::format("eval touch: the lookup table has {} cameras, the rig {}", lut->camera_count(), rig.camera_count()));
  }
  const sim::Truth& truth = rig.truth();
  Clock& clock = rig.clock();
  auto report_progress = [&](const std::string& step, int done, int total) {
    if (progress) progress(step, done, total);
  };
  std::mt19937_64 rng(options.seed);
  uint64_t sequence = 1;

  auto engine = sense::SensingEngine::create(lut, options.sensing);
  if (!engine) return engine.error();
  // The background, with the projector dark and nobody touching.
  const cv::Mat dark(lut->projector_size().height, lut->projector_size().width, CV_8UC1, cv::Scalar(0));
  if (auto s = rig.projector().show(dark); !s) return s.error();
  if (auto s = rig.set_scenario(sim::Scenario{}, clock.now()); !s) return s.error();
  clock.sleep_until(clock.now() + 200 * kMs);
  {
    std::vector<std::vector<cv::Mat>> frames(rig.camera_count());
    for (int k = 0; k < options.sensing.background_frames; ++k) {
      const auto set = sim::render_frame_set(rig, clock.now() + k * kFrame, sequence++);
      for (size_t c = 0; c < set.size(); ++c) frames[c].push_back(set[c]);
    }
    if (auto s = engine->learn_background(frames); !s) return s.error();
  }

  // 1. Targets, one at a time.
  const std::vector<Eigen::Vector2d> targets = grid_targets(*lut, options.targets);
  if (targets.empty()) return make_error("eval touch: the lookup table covers no spot that two cameras see");
  std::normal_distribution<double> aim(0.0, 1.0);
  struct Outcome {
    Eigen::Vector2d target, truth_pro2;
    std::optional<sense::Touch> touch;
    double pro2_error = 0, gfx3_error = 0;
  };
  std::vector<Outcome> outcomes;
  int unreachable = 0, extra_touches = 0;
  json missed_reasons = json::object();
  std::vector<double> pro2_errors, gfx3_errors, disparities, peak_ratios, spreads;
  for (size_t i = 0; i < targets.size(); ++i) {
    if (i % 50 == 0) report_progress("targets", static_cast<int>(i), static_cast<int>(targets.size()));
    const Nanoseconds t0 = clock.now();
    if (auto s = rig.projector().show(target_image(lut->projector_size(), targets[i])); !s) return s.error();
    sim::Scenario s = one_actor(sim::ActorKind::finger, sim::Pro2Target{targets[i]}, 0.0, options.seed + i);
    if (!rig.set_scenario(s, t0)) {
      ++unreachable;  // the true projector's pixel misses the shell there
      continue;
    }
    if (options.aim_noise_mm > 0) {
      const auto at = truth.actors_at(t0);
      const Eigen::Vector3d n = at[0].normal_rig.normalized();
      const Eigen::Vector3d u = n.unitOrthogonal(), v = n.cross(u);
      const Eigen::Vector3d miss = options.aim_noise_mm * (aim(rng) * u + aim(rng) * v);
      s = one_actor(sim::ActorKind::finger, sim::RigTarget{at[0].contact_rig + miss}, 0.0, options.seed + i);
      if (!rig.set_scenario(s, t0)) {
        ++unreachable;
        continue;
      }
    }
    engine->reset_tracking();
    std::optional<sense::FrameSetResult> last;
    for (int k = 0; k < 2; ++k) {
      const Nanoseconds t = t0 + 100 * kMs + k * kFrame;
      auto r = engine->process(sim::render_frame_set(rig, t, sequence++), t);
      if (!r) return r.error();
      last = std::move(*r);
    }
    const auto actor = truth.actors_at(last->timestamp).at(0);
    Outcome o;
    o.target = targets[i];
    o.truth_pro2 = actor.pro2.value_or(targets[i]);
    // The tracked (smoothed) touch is what a user gets; match it to the finger.
    const sense::TouchEvent* event = nullptr;
    for (const auto& e : last->active) {
      if ((e.gfx3.cast<double>() - actor.contact_gfx3).norm() <= kMatchMm &&
          (!event || (e.gfx3.cast<double>() - actor.contact_gfx3).norm() < (event->gfx3.cast<double>() - actor.contact_gfx3).norm())) {
        event = &e;
      }
    }
    extra_touches += static_cast<int>(last->active.size()) - (event ? 1 : 0);
    if (event) {
      const sense::Touch* raw = nearest_touch(last->fusion.touches, actor.contact_gfx3);
      if (raw) {
        o.touch = *raw;
        disparities.push_back(raw->disparity_mm);
        peak_ratios.push_back(raw->peak_ratio);
        spreads.push_back(raw->spread_mm);
      } else {
        o.touch = sense::Touch{};
      }
      o.touch->pro2 = event->pro2;
      o.touch->gfx3 = event->gfx3;
      o.pro2_error = (event->pro2 - o.truth_pro2).norm();
      o.gfx3_error = (event->gfx3.cast<double>() - actor.contact_gfx3).norm();
      pro2_errors.push_back(o.pro2_error);
      gfx3_errors.push_back(o.gfx3_error);
    }
    if (!event) {
      // Why: the nearest rejected candidate's reason, or nothing seen at all.
      const sense::Touch* r = nullptr;
      for (const auto& c : last->fusion.rejected) {
        if ((c.gfx3.cast<double>() - actor.contact_gfx3).norm() <= kMatchMm) r = &c;
      }
      const char* why = r == nullptr ? "not_seen"
                        : r->peak_ratio < options.sensing.fusion.min_peak_ratio ? "faint_peak"
                        : r->hover ? "disparity"
                                   : "low_confidence";
      missed_reasons[why] = missed_reasons.value(why, 0) + 1;
    }
    outcomes.push_back(o);
    clock.sleep_until(t0 + 200 * kMs);
  }
  report_progress("targets", static_cast<int>(targets.size()), static_cast<int>(targets.size()));
  if (auto s = rig.projector().show(dark); !s) return s.error();

  // 2. Hovers and a palm: any accepted touch is a false one.
  std::vector<Eigen::Vector2d> spots;
  for (size_t i = 0; i < targets.size() && static_cast<int>(spots.size()) < options.hover_spots;
       i += std::max<size_t>(1, targets.size() / static_cast<size_t>(options.hover_spots))) {
    spots.push_back(targets[i]);
  }
  json hover_rates;
  json hover_detail = json::object();
  struct HoverCase {
    const char* key;
    sim::ActorKind kind;
    double height;
  };
  for (const HoverCase& h : {HoverCase{"2mm", sim::ActorKind::finger, 2.0}, HoverCase{"5mm", sim::ActorKind::finger, 5.0}, HoverCase{"10mm", sim::ActorKind::finger, 10.0},
                             HoverCase{"palm_20mm", sim::ActorKind::palm, 20.0}}) {
    int frames = 0, false_frames = 0, seen = 0;
    std::vector<double> ratios, widths;
    for (size_t i = 0; i < spots.size(); ++i) {
      if (i % 50 == 0) report_progress(fmt::format("hover {}", h.key), static_cast<int>(i), static_cast<int>(spots.size()));
      const Nanoseconds t0 = clock.now();
      if (!rig.set_scenario(one_actor(h.kind, sim::Pro2Target{spots[i]}, h.height, options.seed + 7919 * i), t0)) continue;
      engine->reset_tracking();
      for (int k = 0; k < 2; ++k) {
        const Nanoseconds t = t0 + 50 * kMs + k * kFrame;
        auto r = engine->process(sim::render_frame_set(rig, t, sequence++), t);
        if (!r) return r.error();
        ++frames;
        false_frames += !r->fusion.touches.empty();
        for (const auto* list : {&r->fusion.rejected, &r->fusion.touches}) {
          for (const auto& c : *list) ratios.push_back(c.peak_ratio), widths.push_back(c.spread_mm);
        }
        seen += !r->fusion.rejected.empty() || !r->fusion.touches.empty();
      }
      clock.sleep_until(t0 + 100 * kMs);
    }
    hover_rates[h.key] = frames > 0 ? static_cast<double>(false_frames) / frames : 1.0;
    hover_detail[h.key] = {{"frames", frames}, {"false_touch_frames", false_frames}, {"frames_seen_and_rejected", seen - false_frames},
                         {"peak_ratio", error_summary(ratios)}, {"spread_mm", error_summary(widths)}};
  }

  // 3. Five fingers dragging at once, through the threaded pipeline: detection, ID switches
  // and the latency from a frame set's arrival to its event.
  engine->reset_tracking();
  SteadyClock wall;
  sense::SensingPipeline pipeline(std::move(*engine), [&] { return wall.now(); });
  std::mutex result_mutex;
  std::condition_variable result_ready;
  std::deque<sense::FrameSetResult> results;
  pipeline.bus().subscribe([&](const sense::FrameSetResult& r) {
    std::lock_guard lock(result_mutex);
    results.push_back(r);
    result_ready.notify_one();
  });
  if (auto s = pipeline.start({}); !s) return s.error();
  auto sense_through_pipeline = [&](const std::vector<cv::Mat>& frames) -> Result<sense::FrameSetResult> {
    const Nanoseconds arrival = wall.now();
    for (size_t c = 0; c < frames.size(); ++c) pipeline.push(static_cast<int>(c), {frames[c], arrival});
    std::unique_lock lock(result_mutex);
    if (!result_ready.wait_for(lock, std::chrono::seconds(10), [&] { return !results.empty(); })) {
      return make_error(fmt::format("eval touch: the pipeline gave no result in 10 s ({})", pipeline.last_error()));
    }
    auto r = std::move(results.front());
    results.pop_front();
    return r;
  };
  // A hand: five fingertips in an arc about 18 mm apart, converted to projector pixels
  // with the table's local scale.
  const std::array<Eigen::Vector2d, 5> hand_mm{Eigen::Vector2d(-36, 8), {-18, -2}, {0, -6}, {18, -2}, {34, 10}};
  int frames_all = 0, frames_total = 0, id_switches = 0, trials_run = 0, frames_extra = 0;
  json switches = json::array();
  std::vector<double> drag_errors;
  std::uniform_int_distribution<size_t> pick(0, targets.size() - 1);
  std::uniform_real_distribution<double> angle(0, 2 * std::numbers::pi);
  for (int trial = 0, attempts = 0; trial < options.drag_trials && attempts < 50 * std::max(1, options.drag_trials); ++attempts) {
    const Eigen::Vector2d centre = targets[pick(rng)];
    const auto here = lut->projector(static_cast<int>(centre.x()), static_cast<int>(centre.y()));
    const auto right = lut->projector(static_cast<int>(centre.x()) + 10, static_cast<int>(centre.y()));
    if (!here || !right) continue;
    const double px_per_mm = 10.0 / std::max(1e-3f, (right->gfx3 - here->gfx3).norm());
    const double a = angle(rng);
    const Eigen::Vector2d drag = 25.0 * px_per_mm * Eigen::Vector2d(std::cos(a), std::sin(a));
    std::array<Eigen::Vector2d, 5> start, end;
    bool ok = true;
    for (size_t f = 0; f < 5 && ok; ++f) {
      start[f] = centre + px_per_mm * hand_mm[f];
      end[f] = start[f] + drag;
      for (const Eigen::Vector2d& p : {start[f], end[f], Eigen::Vector2d(0.5 * (start[f] + end[f]))}) {
        ok = ok && touchable(*lut, static_cast<int>(p.x()), static_cast<int>(p.y()));
      }
    }
    // Fingertips of a real hand are 15 mm apart or more on the surface itself; where the
    // projector sees the face at a slant the pixel offsets above can bring them closer.
    for (size_t f = 0; f + 1 < 5 && ok; ++f) {
      for (const auto* pair : {&start, &end}) {
        const auto a3 = lut->projector_at((*pair)[f]), b3 = lut->projector_at((*pair)[f + 1]);
        ok = ok && a3 && b3 && (a3->gfx3 - b3->gfx3).norm() >= kFingertipSpacingMm;
      }
    }
    if (!ok) continue;
    sim::Scenario s;
    s.seed = options.seed + 104729 * static_cast<uint64_t>(trial);
    for (size_t f = 0; f < 5; ++f) {
      s.actors.push_back({fmt::format("finger{}", f), sim::ActorKind::finger, false,
                          {{0.0, sim::Pro2Target{start[f]}, 0.0}, {options.drag_s, sim::Pro2Target{end[f]}, 0.0},
                           {options.drag_s + 0.2, std::nullopt, std::nullopt}}});
    }
    const Nanoseconds t0 = clock.now();
    if (!rig.set_scenario(s, t0)) continue;
    report_progress("five-finger drags", trial, options.drag_trials);
    ++trial;
    ++trials_run;
    std::array<uint32_t, 5> last_id{};
    const int frames = static_cast<int>(options.drag_s / 1.0 * 60);
    for (int k = 0; k <= frames; ++k) {
      const Nanoseconds t = t0 + k * kFrame;
      auto r = sense_through_pipeline(sim::render_frame_set(rig, t, sequence++));
      if (!r) return r.error();
      const auto actors = truth.actors_at(t);
      std::vector<bool> used(r->active.size(), false);
      int matched = 0;
      for (size_t f = 0; f < 5 && f < actors.size(); ++f) {
        int best = -1;
        double best_d = kMatchMm;
        for (size_t e = 0; e < r->active.size(); ++e) {
          const double d = (r->active[e].gfx3.cast<double>() - actors[f].contact_gfx3).norm();
          if (!used[e] && d <= best_d) best_d = d, best = static_cast<int>(e);
        }
        if (best < 0) continue;
        used[static_cast<size_t>(best)] = true;
        ++matched;
        drag_errors.push_back(best_d);
        const uint32_t id = r->active[static_cast<size_t>(best)].id;
        if (last_id[f] != 0 && id != last_id[f]) {
          ++id_switches;
          switches.push_back({{"trial", trial - 1}, {"frame", k}, {"finger", f}, {"from", last_id[f]}, {"to", id}});
        }
        last_id[f] = id;
      }
      ++frames_total;
      frames_all += matched == 5;
      frames_extra += r->active.size() > 5;
      if (matched < 5 && std::getenv("TOUCHSHELL_EVAL_DEBUG")) {
        for (const auto& who : actors) fmt::print(stderr, "\n  trial {} frame {}: finger {} at {:.1f} {:.1f} {:.1f}", trial - 1, k, who.name, who.contact_gfx3.x(), who.contact_gfx3.y(), who.contact_gfx3.z());
        for (const auto& c : r->fusion.touches) fmt::print(stderr, "\n     touch at {:.1f} {:.1f} {:.1f} cameras {} conf {:.2f} ratio {:.2f}", c.gfx3.x(), c.gfx3.y(), c.gfx3.z(), fmt::join(c.cameras, ","), c.confidence, c.peak_ratio);
        for (const auto& c : r->fusion.rejected) fmt::print(stderr, "\n     rejected at {:.1f} {:.1f} {:.1f} cameras {} conf {:.2f} ratio {:.2f} disp {:.1f}", c.gfx3.x(), c.gfx3.y(), c.gfx3.z(), fmt::join(c.cameras, ","), c.confidence, c.peak_ratio, c.disparity_mm);
      }
    }
    // Hands off: the tracks end before the next trial.
    if (auto st = rig.set_scenario(sim::Scenario{}, clock.now()); !st) return st.error();
    for (int k = 0; k < options.sensing.tracking.frames_to_up + 1; ++k) {
      auto r = sense_through_pipeline(sim::render_frame_set(rig, clock.now() + (k + 1) * kFrame, sequence++));
      if (!r) return r.error();
    }
    clock.sleep_until(t0 + static_cast<Nanoseconds>((options.drag_s + 0.5) * 1e9));
  }
  const sense::LatencyStats latency = pipeline.latency();
  pipeline.stop();

  // The report.
  json report;
  const int detected = static_cast<int>(pro2_errors.size());
  report["targets"] = static_cast<int>(outcomes.size());
  report["detected"] = detected;
  report["recall"] = outcomes.empty() ? 0.0 : static_cast<double>(detected) / static_cast<double>(outcomes.size());
  report["targets_unreachable"] = unreachable;
  report["extra_touches"] = extra_touches;
  report["missed_reasons"] = missed_reasons;
  report["aim_noise_mm"] = options.aim_noise_mm;
  report["seed"] = options.seed;
  report["pro2_px"] = error_summary(pro2_errors);
  report["gfx3_mm"] = error_summary(gfx3_errors);
  report["contact_disparity_mm"] = error_summary(disparities);
  report["contact_peak_ratio"] = error_summary(peak_ratios);
  report["contact_spread_mm"] = error_summary(spreads);
  report["hover_false_touch_rate"] = hover_rates;
  report["hover"] = hover_detail;
  report["multitouch_all_detected_rate"] = frames_total > 0 ? static_cast<double>(frames_all) / frames_total : 0.0;
  report["multitouch"] = {{"trials", trials_run}, {"min_fingertip_spacing_mm", kFingertipSpacingMm}, {"frames", frames_total}, {"frames_all_five", frames_all}, {"frames_with_extra_touches", frames_extra},
                          {"drag_gfx3_mm", error_summary(drag_errors)}};
  report["id_switches"] = id_switches;
  report["id_switch_list"] = switches;
  report["latency_ms"] = {{"p50", latency.p50_ms}, {"p99", latency.p99_ms}, {"max", latency.max_ms}, {"samples", latency.samples},
                          {"measures", "from a frame set's arrival at the pipeline to its published event"}};

  // The picture, like the paper's Figure 7: the table's cover in grey, each target as a
  // crosshair, each detection as a dot coloured by its GFX3 error (0 to 3 mm), misses red.
  const ImageSize p = lut->projector_size();
  constexpr int kShrink = 2;
  const int legend_h = 70;
  cv::Mat picture(p.height / kShrink + legend_h, p.width / kShrink, CV_8UC3, cv::Scalar(24, 24, 24));
  for (int y = 0; y < p.height / kShrink; ++y) {
    for (int x = 0; x < p.width / kShrink; ++x) {
      if (lut->projector(x * kShrink, y * kShrink)) picture.at<cv::Vec3b>(y, x) = cv::Vec3b(70, 70, 70);
    }
  }
  constexpr double kWorstMm = 3.0;
  for (const Outcome& o : outcomes) {
    const cv::Point t(static_cast<int>(o.target.x() / kShrink), static_cast<int>(o.target.y() / kShrink));
    if (!o.touch) {
      cv::drawMarker(picture, t, cv::Scalar(40, 40, 255), cv::MARKER_TILTED_CROSS, 14, 2);
      continue;
    }
    cv::drawMarker(picture, t, cv::Scalar(200, 200, 200), cv::MARKER_CROSS, 8, 1);
    const cv::Point d(static_cast<int>(o.touch->pro2.x() / kShrink), static_cast<int>(o.touch->pro2.y() / kShrink));
    cv::circle(picture, d, 4, turbo(o.gfx3_error / kWorstMm), cv::FILLED, cv::LINE_AA);
  }
  const int y0 = p.height / kShrink + 12;
  for (int x = 0; x < 256; ++x) cv::line(picture, {20 + x, y0}, {20 + x, y0 + 16}, turbo(x / 255.0));
  cv::putText(picture, "0", {16, y0 + 34}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  cv::putText(picture, fmt::format("{:.0f} mm", kWorstMm), {258, y0 + 34}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230), 1,
              cv::LINE_AA);
  cv::putText(picture, "GFX3 error", {110, y0 + 34}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  const auto mean_of = [](const json& j, const char* k) { return j.contains(k) ? j[k].get<double>() : 0.0; };
  const cv::Scalar text(230, 230, 230);
  cv::putText(picture,
              fmt::format("{} targets, recall {:.1f} %; mean error PRO2 {:.2f} px, GFX3 {:.2f} mm", outcomes.size(),
                          100 * report["recall"].get<double>(), mean_of(report["pro2_px"], "mean"), mean_of(report["gfx3_mm"], "mean")),
              {320, y0 + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, text, 1, cv::LINE_AA);
  cv::putText(picture, "cross: target; dot: detection, coloured by its error; red x: missed", {320, y0 + 34}, cv::FONT_HERSHEY_SIMPLEX,
              0.45, text, 1, cv::LINE_AA);
  return TouchEvalResult{std::move(report), std::move(picture)};
}

}  // namespace touchshell::eval
