// The daemon's accuracy test, stepped on the main loop: one target at a time, the sim finger
// on a sim board (a person on hardware), the run stored with its calibration.

#include <fmt/format.h>

#include "daemon_impl.h"

namespace touchshell::app {

void Daemon::show_accuracy_target() {
  const AccuracyTarget* target = accuracy_ ? accuracy_->current() : nullptr;
  training_->show_target(target ? std::optional<Eigen::Vector2d>(target->pro2) : std::nullopt);
  if (!target || !board_devices_ || !board_devices_->rig()) return;  // on hardware a person touches it
  // The sim finger lands on the target (missing it by the aim noise), holds, and lifts.
  Eigen::Vector2d aim = target->pro2;
  if (accuracy_noise_mm_ > 0 && target->mm_per_px > 0) {
    std::normal_distribution<double> noise(0, accuracy_noise_mm_ / target->mm_per_px);
    aim += Eigen::Vector2d(noise(accuracy_rng_), noise(accuracy_rng_));
  }
  sim::Scenario scenario;
  sim::Actor finger;
  finger.name = "accuracy-test";
  // Held for 1.5 s: long enough for sensing on a loaded machine, whose cameras may fall
  // to a few frames a second.
  finger.keys = {{0.0, sim::Pro2Target{aim}, 20.0}, {0.3, std::nullopt, 0.0}, {1.8, std::nullopt, 0.0}, {2.0, std::nullopt, 20.0}};
  scenario.actors.push_back(finger);
  if (auto s = board_devices_->rig()->set_scenario(scenario, accuracy_->current_since() + 200'000'000); !s) report_error("accuracy test: " + s.error().message);
}

nlohmann::json Daemon::accuracy_snapshot() const {
  nlohmann::json results = nlohmann::json::array();
  for (const auto& r : accuracy_->results()) results.push_back(r.to_json());
  nlohmann::json j{{"running", !accuracy_->done()}, {"done", accuracy_->results().size()}, {"total", accuracy_->total()},
                   {"results", results}, {"summary", accuracy_summary(accuracy_->results())}, {"run_id", nullptr}};
  if (const AccuracyTarget* t = accuracy_->current()) j["current"] = {t->pro2.x(), t->pro2.y()};
  return j;
}

void Daemon::publish_accuracy() {
  nlohmann::json j = accuracy_snapshot();
  std::lock_guard lock(accuracy_mutex_);
  accuracy_json_ = std::move(j);
}

void Daemon::step_accuracy_test() {
  for (const ProbeTouch& p : training_->take_probe_touches()) accuracy_->touched(p.t, p.pro2, p.gfx3);
  if (accuracy_->advance(rig_now())) {
    const AccuracyResult& r = accuracy_->results().back();
    hub_.publish("accuracy", r.to_json());
    daemon_log().info("accuracy test: target {}/{} {}", accuracy_->results().size(), accuracy_->total(),
                  r.missed ? std::string("missed") : fmt::format("{:.2f} mm ({:.1f} px)", r.error_mm, r.error_px));
    if (accuracy_->done()) {
      finish_accuracy_test();
      return;
    }
    show_accuracy_target();
    publish_accuracy();
  }
}

// The run is stored before the panel sees the test end: a reader that finds it no longer
// running also finds its run_id (null only when the store refused it, which is reported).
// Publishing first let a reader see the end with no run_id yet.
void Daemon::finish_accuracy_test() {
  if (training_) training_->show_target(std::nullopt);
  nlohmann::json finished = accuracy_snapshot();  // not running: the test is done (or stopped)
  const nlohmann::json run{{"results", finished["results"]}, {"summary", finished["summary"]}, {"stopped_early", finished["done"] != finished["total"]}};
  auto id = store_->add_accuracy_run(calibration_ ? std::optional<int64_t>(calibration_->id) : std::nullopt, accuracy_started_, run);
  if (!id) {
    report_error("accuracy test: " + id.error().message);
  } else {
    finished["run_id"] = *id;
  }
  {
    std::lock_guard lock(accuracy_mutex_);
    accuracy_json_ = std::move(finished);
  }
  daemon_log().info("accuracy test done: {}", run["summary"].dump());
  hub_.publish("accuracy_done", accuracy_test());
  accuracy_.reset();
  publish_state();
}

// The sim finger's path for the panel's virtual finger: down onto the first point, along
// the rest, up after the last (at least 0.3 s on the shell, so that sensing sees it).
sim::Scenario Daemon::finger_scenario(const std::vector<web::FingerPoint>& points, bool hover) {
  const double on = hover ? 10.0 : 0.0, off = 25.0, land_s = 0.15;
  sim::Actor finger;
  finger.name = "panel";
  finger.keys.push_back({0.0, sim::Pro2Target{Eigen::Vector2d(points.front().u, points.front().v)}, off});
  for (const auto& p : points) finger.keys.push_back({land_s + p.t_s, sim::Pro2Target{Eigen::Vector2d(p.u, p.v)}, on});
  const double last = land_s + std::max(points.back().t_s, 0.3);
  if (last > finger.keys.back().t_s) finger.keys.push_back({last, std::nullopt, on});
  finger.keys.push_back({last + land_s, std::nullopt, off});
  sim::Scenario scenario;
  scenario.actors.push_back(std::move(finger));
  return scenario;
}

}  // namespace touchshell::app
