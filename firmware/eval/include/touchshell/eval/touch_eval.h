#pragma once
// The reverse-touch protocol of the paper (§6), on the simulated rig: visual targets are
// projected one at a time, the sim finger touches the true surface point under each, and
// sensing (which sees only camera frames and the lookup table) reports where it felt it.
// Then hovers, a palm, five fingers dragging at once, and the latency of the threaded
// pipeline. docs/sensing.md describes every number of the report.

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <opencv2/core.hpp>

#include "touchshell/core/lookup_table.h"
#include "touchshell/sense/engine.h"
#include "touchshell/sim/rig.h"

namespace touchshell::eval {

struct TouchEvalOptions {
  int targets = 600;          // at least this many, on a grid over everything the table covers
  uint64_t seed = 1;
  double aim_noise_mm = 0;    // sd of the finger's miss of each target, along the surface
  int hover_spots = 200;      // spots for the hovering fingers (5 and 10 mm) and the palm
  int drag_trials = 20;       // five-finger drags
  double drag_s = 0.6;
  sense::SensingOptions sensing;
};

using Progress = std::function<void(const std::string& step, int done, int total)>;

struct TouchEvalResult {
  nlohmann::json report;  // eval.json
  cv::Mat picture;        // targets and detections in PRO2, error as colour (BGR)
};

// The rig must be the one the table was calibrated on, in IR mode, with a stepped clock.
Result<TouchEvalResult> evaluate_touch(sim::Rig& rig, std::shared_ptr<const LookupTable> lut, const TouchEvalOptions& options,
                                       const Progress& progress = {});

// The target the paper projects: concentric circles with a crosshair at `pro2`, white on
// black, on an image of the projector's size.
cv::Mat target_image(ImageSize projector, const Eigen::Vector2d& pro2);

// mean, sd, p95, and mean and sd without the worst 10 %, of a set of errors.
nlohmann::json error_summary(std::vector<double> errors);

}  // namespace touchshell::eval
