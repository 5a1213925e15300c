#pragma once
// The simulated rig: a shell, cameras, a projector, IR lights, GPIO lines and a checkerboard
// jig, forming camera images physically (DESIGN.md §4). Its cameras, projector and GPIO
// lines are ordinary device backends; its ground truth is a separate interface (truth.h).
//
// Threads: camera(i).next_frame() may be called from one thread per camera; show(),
// set_active(), set_scenario() and show_jig() from any thread.

#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "touchshell/core/board.h"
#include "touchshell/core/result.h"
#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/checkerboard_jig.h"
#include "touchshell/devices/clock.h"
#include "touchshell/devices/device_set.h"
#include "touchshell/devices/gpio_line.h"
#include "touchshell/devices/projector_output.h"
#include "touchshell/sim/scenario.h"
#include "touchshell/sim/truth.h"

namespace touchshell::sim {

class Rig : public DeviceSet {
 public:
  // Builds the shell and precomputes every camera pixel's view of it (the per-frame work is
  // then image arithmetic). The board must have a sim section. The clock must outlive the rig.
  static Result<std::unique_ptr<Rig>> create(const Board& board, Clock& clock);
  virtual ~Rig() = default;

  virtual size_t camera_count() const = 0;
  virtual CameraSource& camera(size_t index) = 0;
  // Every camera, in the board's order.
  std::vector<CameraSource*> camera_sources() override = 0;
  ProjectorOutput& projector() override = 0;
  // The line with this role, or null when the board has none.
  virtual GpioLine* gpio(std::string_view role) = 0;
  // Every line, in the board's order.
  std::vector<GpioLine*> gpio_lines() override = 0;
  Clock& clock() override = 0;

  // Plays a scenario with its time 0 at `start`. Places every key on the surface now, so an
  // unknown spot or a projector pixel that misses the shell is an error here.
  virtual Status set_scenario(const Scenario& scenario, Nanoseconds start) = 0;
  // Removes the shell and shows the checkerboard at pose `view` (0 .. jig views - 1), or
  // puts the shell back (nullopt), as a technician does on the bench.
  virtual Status show_jig(std::optional<int> view) = 0;
  // Removes the shell and gives the board to the scripted person (sim/jig_script.h), who
  // moves it from now on until show_jig(nullopt).
  virtual Status move_jig_by_hand() = 0;
  // The same, as the device interface calibration uses.
  virtual CheckerboardJig& checkerboard_jig() = 0;
  CheckerboardJig* calibration_jig() override { return &checkerboard_jig(); }

  // The frame camera `index` captures at time t: what next_frame() returns, without waiting
  // (for tests and benchmarks). Deterministic in (seed, camera, sequence).
  virtual cv::Mat render(size_t index, Nanoseconds t, uint64_t sequence) const = 0;

  // For evaluation code and tests only.
  virtual const Truth& truth() const = 0;
};

// Every camera's frame at time t (Rig::render), one thread per camera: a frame set as
// sensing takes it, for tests, evaluation and demonstrations.
std::vector<cv::Mat> render_frame_set(const Rig& rig, Nanoseconds t, uint64_t sequence);

}  // namespace touchshell::sim
