#pragma once
// The whole per-frame-set work of sensing, on one thread: each camera's frame segmented
// against its background, the blobs carried into projector space, fused into touches, and
// tracked into events. The threaded run time (pipeline.h), the evaluation and the benchmark
// all go through this one class.

#include <nlohmann/json_fwd.hpp>

#include <memory>
#include <span>
#include <vector>

#include "touchshell/core/lookup_table.h"
#include "touchshell/sense/fusion.h"
#include "touchshell/sense/segmentation.h"
#include "touchshell/sense/tracking.h"

namespace touchshell::sense {

// Every setting of sensing; docs/sensing.md gives each one's meaning and default.
struct SensingOptions {
  BackgroundOptions background;
  BlobOptions blobs;
  FusionOptions fusion;
  TrackerOptions tracking;
  int grid_scale = 4;          // projector pixels per contour cell, each way
  int adapt_every = 30;        // frame sets between slow background adaptations (0: never)
  int background_frames = 8;   // frame sets a background capture averages
  Status check() const;
};

// Reads the settings that `settings` names over the defaults; an unknown key or a value out
// of range is an error naming it. The keys are those of docs/sensing.md.
Result<SensingOptions> sensing_options_from_json(const nlohmann::json& settings, const std::string& source);

struct FrameSetResult {
  Nanoseconds timestamp = 0;
  Fusion fusion;                   // this frame set's touches, and what was rejected
  std::vector<TouchEvent> events;  // down, move and up
  std::vector<TouchEvent> active;  // every live touch after this frame set
};

class SensingEngine {
 public:
  // The table must outlive nothing: the engine shares it.
  static Result<SensingEngine> create(std::shared_ptr<const LookupTable> lut, const SensingOptions& options);

  // frames[c]: camera c's frames with no touch present (at least two).
  Status learn_background(const std::vector<std::vector<cv::Mat>>& frames);
  bool has_background() const { return !backgrounds_.empty(); }

  // One frame per camera, in the table's camera order; an empty one leaves that camera out
  // (it delivered nothing: the others still sense).
  Result<FrameSetResult> process(std::span<const cv::Mat> frames, Nanoseconds timestamp);

  const LookupTable& lut() const { return *lut_; }
  const SensingOptions& options() const { return options_; }
  const ProjectorGrid& grid() const { return grid_; }
  int camera_count() const { return lut_->camera_count(); }
  void reset_tracking() { tracker_.reset(); }

 private:
  SensingEngine(std::shared_ptr<const LookupTable> lut, const SensingOptions& options);
  std::shared_ptr<const LookupTable> lut_;
  SensingOptions options_;
  ProjectorGrid grid_;
  std::vector<CameraToProjector> pixels_;  // per camera: the table's camera pixels as grids
  std::vector<BackgroundModel> backgrounds_;
  TouchTracker tracker_;
  uint64_t frame_sets_ = 0;
};

}  // namespace touchshell::sense
