#pragma once
// The accuracy test (the paper's reverse touch test, live on the appliance): targets are
// shown on the head one at a time, somebody (on a sim board, the sim finger) touches each,
// and each detected touch is compared with where its target was drawn. Pure: the daemon
// feeds it the time and the touches and does what it says.

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <optional>
#include <string_view>
#include <vector>

#include "touchshell/core/lookup_table.h"
#include "touchshell/devices/clock.h"

namespace touchshell::app {

struct AccuracyTarget {
  Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
  double mm_per_px = 0;  // the surface's scale there (aim noise)
};

// `count` targets spread over the projector pixels the table covers that at least two
// cameras see: farthest-point sampling over a 16-pixel grid, starting nearest the middle.
// Fewer when the table covers fewer such pixels.
std::vector<AccuracyTarget> accuracy_targets(const LookupTable& lut, int count);

struct AccuracyResult {
  AccuracyTarget target;
  bool missed = true;
  Eigen::Vector2d detected_pro2 = Eigen::Vector2d::Zero();
  Eigen::Vector3f detected_gfx3 = Eigen::Vector3f::Zero();
  double error_px = 0, error_mm = 0;
  nlohmann::json to_json() const;
};

// {"mean_mm", "p95_mm", "max_mm", "mean_px", "missed", "targets"} over the hits.
nlohmann::json accuracy_summary(const std::vector<AccuracyResult>& results);

struct AccuracyTestOptions {
  double show_s = 0.4;     // the target alone before a touch counts
  double timeout_s = 4.0;  // a target nobody touched is a miss after this
  double settle_s = 1.8;   // after a touch, before the next target (the finger lifts)
};

class AccuracyTest {
 public:
  AccuracyTest(std::vector<AccuracyTarget> targets, Nanoseconds start, AccuracyTestOptions options = {});
  // The target to show now; nullopt once done.
  const AccuracyTarget* current() const;
  // When the current target appeared (the daemon places the sim finger from it).
  Nanoseconds current_since() const { return since_; }
  // A touch came down at `pro2`/`gfx3` at time `t`: the first after show_s is the target's.
  void touched(Nanoseconds t, const Eigen::Vector2d& pro2, const Eigen::Vector3f& gfx3);
  // Moves on when the target was touched and settled, or timed out. True when a target's
  // result was just added (then results().back() is it).
  bool advance(Nanoseconds now);
  void stop() { done_ = true; }
  bool done() const { return done_ || next_ >= targets_.size(); }
  size_t total() const { return targets_.size(); }
  const std::vector<AccuracyResult>& results() const { return results_; }

 private:
  std::vector<AccuracyTarget> targets_;
  AccuracyTestOptions options_;
  size_t next_ = 0;
  Nanoseconds since_ = 0;
  std::optional<AccuracyResult> pending_;  // touched, settling
  Nanoseconds touched_at_ = 0;
  std::vector<AccuracyResult> results_;
  bool done_ = false;
};

}  // namespace touchshell::app
