#pragma once
// The daemon's training mode, and how it gets there: boot finds the shell's active
// calibration in the store and loads it (or says why it cannot), a first boot calibrates
// (calibration_run.h), and training runs sensing, the patient and the projector together, storing the
// session's events.

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "touchshell/app/calibration_run.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/core/board.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/core/mesh.h"
#include "touchshell/devices/device_set.h"
#include "touchshell/patient/speech.h"
#include "touchshell/sim/rig.h"
#include "touchshell/store/store.h"
#include "touchshell/patient/findings.h"
#include "touchshell/patient/patient.h"
#include <nlohmann/json.hpp>
#include <functional>
#include <opencv2/core.hpp>
#include <Eigen/Core>

namespace touchshell::app {

// What boot does, from what the store has. Pure.
enum class BootState { training, calibration_needed, calibrating };
const char* to_string(BootState state);
struct BootDecision {
  BootState state = BootState::calibration_needed;
  std::string reason;
};
// `loaded`: loading the active calibration (an error when there is none or it is broken).
// `may_calibrate`: a first boot calibrates by itself; `cameras_missing`: why it cannot
// (no camera calibration stored and no jig to make one), empty when it can.
BootDecision decide_boot(bool has_active_calibration, const Status& loaded, bool may_calibrate, const std::string& cameras_missing = "");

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

struct TrainingOptions {
  std::optional<sim::Scenario> scenario;  // sim boards: fingers to play once sensing is ready
  sim::Rig* rig = nullptr;                // sim boards: the rig the devices are (the scenario plays there)
  patient::AudioSink* audio = nullptr;    // the board's speaker (ALSA); null: WAV files into audio_folder
  std::filesystem::path audio_folder;     // the patient's speech as WAV (the board's wav audio)
  double blend_s = 0.5;                   // the face's blend into new findings
  // Each event as it is stored (touches, answers, mode changes, manual responses), on the
  // thread that calls step(): the web's event stream.
  std::function<void(const store::EventRecord&)> on_event;
};

// A touch seen while a target is shown (the accuracy test), in projector pixels and GFX3.
struct ProbeTouch {
  Nanoseconds t = 0;
  Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
};

struct CameraHealth {
  std::string name;
  double fps = 0;
  uint64_t frames = 0;
};

struct TrainingStats {
  uint64_t frame_sets = 0, touches = 0, answers = 0, rendered = 0, late_frames = 0;
  double latency_p50_ms = 0, latency_p99_ms = 0;  // the whole run's, after stop()
  // Over the last 10 s: frame sets a second, and the latency from a frame set's capture to
  // its touches (the web's status, the load benchmark).
  double recent_fps = 0, recent_p50_ms = 0, recent_p99_ms = 0;
  // Over the pipeline's last 2,048 frame sets: the time between the first and the last
  // capture of a set's frames (frame_pairing.h).
  double set_spread_p50_ms = 0, set_spread_p99_ms = 0;
};

class TrainingMode {
 public:
  // Starts sensing on the devices' cameras, the patient, and the render loop presenting to
  // their projector; begins a session in the store.
  static Result<std::unique_ptr<TrainingMode>> start(const Board& board, DeviceSet& devices, const LoadedCalibration& calibration, store::Store& store,
                                                     const std::string& shell, const TrainingOptions& options);
  ~TrainingMode();
  // From the main loop: the touches sensing found go to the patient and the store; the
  // newest scene goes to the render thread.
  Status step();
  // Stops the threads, releases the cameras, ends the session.
  void stop();
  TrainingStats stats() const;

  // The patient, from the main loop. Each change is stored as a session event.
  // `blend_s`: the face's change into them (empty: the options' blend_s).
  Status set_findings(const patient::Findings& findings, std::optional<double> blend_s = std::nullopt);
  const patient::Findings& findings() const;
  Status respond_action(const std::string& action);  // an error names an unknown action
  Status respond_line(const std::string& line);      // an error names an unknown line
  Status respond_command(const std::string& command);  // an exam command; an error names an unknown one
  // Words typed by the instructor (`by` "instructor") or a case's line ("case"), said as the
  // patient says anything (dysarthria, aphasia, lip-sync).
  Status say_text(const std::string& text, const std::string& by = "instructor");
  // The lines the patient says from now on (a case's; the defaults otherwise).
  void set_lines(patient::PatientLines lines);
  const patient::PatientLines& lines() const;
  // A record of the session that is not the patient's (a case's start, steps and end).
  void record(const std::string& kind, nlohmann::json detail);
  int64_t session() const;  // the store's session this run writes
  // Its lookup table: the calibration's, with the face's regions baked in.
  const LookupTable& lookup_table() const;
  void set_idle_life(bool on);                         // blinks and eye movements between commands
  // "Follow my finger": the eyes turn to the surface point a projector pixel lights; empty:
  // back to rest. An error: the pixel lights no point of the shell.
  Status look_at(std::optional<Eigen::Vector2d> pro2);
  bool speaking() const;
  // The last utterance as WAV and its number; nullopt before the first. Thread-safe.
  std::optional<std::pair<uint64_t, std::string>> latest_speech() const;

  // Shows a target at this projector pixel instead of the face (nullopt: the face again).
  // While one is shown, touches go to take_probe_touches() instead of the patient.
  void show_target(std::optional<Eigen::Vector2d> pro2);
  std::vector<ProbeTouch> take_probe_touches();
  // Shows `picture` instead of the face (and any target) while it is not empty; sensing and
  // the patient go on. On the main loop, like show_target.
  void show_cover(cv::Mat picture);

  // The newest pictures (thread-safe, shared, not copied): what the projector shows, and
  // each camera's newest frame; empty before the first.
  cv::Mat projector_picture() const;
  cv::Mat camera_picture(size_t camera) const;
  // Frames a second per camera since the last call.
  std::vector<CameraHealth> camera_health();

 private:
  struct Impl;
  explicit TrainingMode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace touchshell::app
