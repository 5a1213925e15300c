#pragma once
// What the patient's commands share: a calibration's pieces the patient needs (the
// projector, the head fitted to the scanned surface, the table with its regions baked in),
// and, on a sim board, fingers put down through the rig and felt by sensing on that table.

#include <Eigen/Core>
#include <filesystem>
#include <memory>
#include <optional>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/core/board.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/devices/clock.h"
#include "touchshell/patient/regions.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/sense/engine.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {

struct CalibratedPatient {
  calib::ProjectorFileEntry projector;
  render::FittedHead fitted;
  std::unique_ptr<patient::FaceLocator> locator;
  std::shared_ptr<const LookupTable> lut;
};

// `content_file`: the head as .glb; empty: the generated default head.
Result<CalibratedPatient> load_calibrated_patient(const Board& board, const std::filesystem::path& dir, const std::string& content_file);

// A sim board's rig in IR, nobody touching, with sensing on `lut` and its background learnt.
class SimTouches {
 public:
  static Result<std::unique_ptr<SimTouches>> create(const Board& board, std::shared_ptr<const LookupTable> lut);
  SimTouches(const SimTouches&) = delete;
  SimTouches& operator=(const SimTouches&) = delete;

  // Fingers put down on the surface points these projector pixels light, each `start_s`
  // after the first; the touch downs sensing reports for them, their timestamps from the
  // first finger's contact. `first_camera`, if given, gets camera 0's frame where the first
  // down was seen. The fingers stay down until the next call.
  Result<std::vector<sense::TouchEvent>> fingers_down(const std::vector<std::pair<Eigen::Vector2d, double>>& fingers, uint64_t seed,
                                                      cv::Mat* first_camera = nullptr);
  sim::Rig& rig() { return *rig_; }
  SteppedClock& clock() { return clock_; }
  uint64_t next_sequence() { return sequence_++; }

 private:
  SimTouches() = default;
  SteppedClock clock_;  // before the rig, which keeps a reference to it
  std::unique_ptr<sim::Rig> rig_;
  std::optional<sense::SensingEngine> engine_;
  uint64_t sequence_ = 1;
};

// The projector pixel (every `step`-th) deepest inside `region` on the table, seen by two
// cameras; with `side` (+1 the patient's left, -1 the right) only points at least
// `from_midline_mm` to that side of the face's midline.
std::optional<Eigen::Vector2d> deepest_pixel(const CalibratedPatient& p, patient::Region region, std::optional<int> side = std::nullopt,
                                             double from_midline_mm = 8, int step = 8);

}  // namespace touchshell::cli
