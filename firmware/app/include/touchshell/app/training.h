#pragma once
// The daemon's training mode, and how it gets there: boot finds the shell's active
// calibration in the store and loads it (or says why it cannot), a first boot on a sim board
// calibrates, and training runs sensing, the patient and the projector together, storing the
// session's events.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/core/board.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/core/mesh.h"
#include "touchshell/sim/rig.h"
#include "touchshell/store/store.h"

namespace touchshell::app {

// What boot does, from what the store has. Pure.
enum class BootState { training, calibration_needed, calibrating };
const char* to_string(BootState state);
struct BootDecision {
  BootState state = BootState::calibration_needed;
  std::string reason;
};
// `loaded`: loading the active calibration (an error when there is none or it is broken).
BootDecision decide_boot(bool has_active_calibration, const Status& loaded, bool may_calibrate);

struct LoadedCalibration {
  int64_t id = 0;
  std::filesystem::path folder;
  calib::ProjectorFileEntry projector;
  TriangleMesh surface;
  std::shared_ptr<const LookupTable> lut;
};

// The shell's active calibration: its record, its lookup table from the blob store (checked:
// the hash, then the table's own checksum and board), its projector and surface. Any problem
// is an error that says what is wrong with which file.
Result<LoadedCalibration> load_active_calibration(store::Store& store, const Board& board, const std::string& shell);

// Runs `touchshell calibrate` in a child process into `out` (a crash or a hang there leaves
// the daemon and its watchdog alive), logging its progress lines through `progress`; then
// stores its lookup table and makes it the shell's candidate, and activates it only if the
// calibration passed its gates. Blocks; run it off the main loop.
Status calibrate_into_store(const std::filesystem::path& tool, const std::filesystem::path& board_file, const std::filesystem::path& out,
                            store::Store& store, const std::string& shell, const std::function<void(const std::string&)>& progress);

// The touchshell tool beside the daemon (installed) or in the build tree.
std::filesystem::path find_tool();

struct TrainingOptions {
  std::optional<sim::Scenario> scenario;  // sim boards: fingers to play once sensing is ready
  std::filesystem::path audio_folder;     // the patient's speech as WAV (the board's wav audio)
};

struct TrainingStats {
  uint64_t frame_sets = 0, touches = 0, answers = 0, rendered = 0, late_frames = 0;
  double latency_p50_ms = 0, latency_p99_ms = 0;
};

class TrainingMode {
 public:
  // Starts sensing on the rig's cameras, the patient, and the render loop presenting to the
  // rig's projector; begins a session in the store.
  static Result<std::unique_ptr<TrainingMode>> start(const Board& board, sim::Rig& rig, const LoadedCalibration& calibration, store::Store& store,
                                                     const std::string& shell, const TrainingOptions& options);
  ~TrainingMode();
  // From the main loop: the touches sensing found go to the patient and the store; the
  // newest scene goes to the render thread.
  Status step();
  // Stops the threads, releases the cameras, ends the session.
  void stop();
  TrainingStats stats() const;

 private:
  struct Impl;
  explicit TrainingMode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace touchshell::app
