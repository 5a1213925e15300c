#pragma once
// The daemon: the state machine of DESIGN.md §5 on the main loop, and the web panel's
// Appliance. Private to firmware/app. Its members are defined along what they do:
//   daemon.cpp              boot, the main loop and the stop (run), run_daemon()
//   daemon_web.cpp          the panel's side (web::Appliance): each change a main-loop task
//   daemon_states.cpp       the state it is in, entering it, the devices' life cycle, the status
//   daemon_calibration.cpp  boot's decision, and a calibration's start and end
//   daemon_accuracy.cpp     the accuracy test and the sim finger's paths

#include <atomic>
#include <chrono>
#include <deque>
#include <filesystem>
#include <future>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "board_devices.h"
#include "main_loop_tasks.h"
#include "touchshell/app/accuracy_test.h"
#include "touchshell/app/calibration_run.h"
#include "touchshell/app/case_library.h"
#include "touchshell/app/daemon.h"
#include "touchshell/app/notify.h"
#include "touchshell/app/training.h"
#include "touchshell/core/board.h"
#include "touchshell/core/log.h"
#include "touchshell/patient/case.h"
#include "touchshell/patient/patient.h"
#include "touchshell/sim/rig.h"
#include "touchshell/store/store.h"
#include "touchshell/web/request.h"
#include "touchshell/web/server.h"

namespace touchshell::app {

inline spdlog::logger& daemon_log() {
  static spdlog::logger& l = log::category("daemon");
  return l;
}

// How long systemd's watchdog waits while the main loop loads a calibration (decide()) or
// enters its state (enter()): after a recalibration, on another shell, on a calibration
// made active from the panel. 2 s and 3.6 s on the sim board here; a web task waits 60 s.
inline constexpr std::chrono::seconds kLongStepWatchdog{60};

// A camera delivers when it keeps up with a tenth of the best camera's rate (and at least
// one frame a second): on a loaded machine the cameras slow down, unevenly, while an
// unplugged one stops.
bool camera_delivers(const std::vector<CameraHealth>& health, size_t i);
// Each camera that does not deliver, and its rate; empty when all do.
std::string camera_problems(const std::vector<CameraHealth>& health);

class Daemon final : public web::Appliance {
 public:
  Daemon(const DaemonOptions& options, Board board, std::unique_ptr<store::Store> store, std::optional<sim::Scenario> scenario,
         std::filesystem::path state);

  // Boots, runs the main loop until a stop signal (or --run-for), stops; the exit code.
  int run();

  // web::Appliance (daemon_web.cpp)
  nlohmann::json status() override;
  std::string shell() override;
  nlohmann::json shells() override;
  nlohmann::json mount_shell(const std::string& name) override;
  bool simulated() override { return board_.sim.has_value(); }
  nlohmann::json set_findings(const nlohmann::json& request) override;
  nlohmann::json responses() override;
  void respond(const std::string& action, const std::string& line, const std::string& command) override;
  void look_at(std::optional<std::pair<double, double>> pro2) override;
  std::optional<std::string> latest_speech_wav() override;
  void start_calibration(bool redo_cameras, bool live_cameras) override;
  nlohmann::json calibration_progress() override;
  nlohmann::json activate_calibration(std::optional<int64_t> id) override;
  void start_accuracy_test(int targets, double aim_noise_mm) override;
  void stop_accuracy_test() override;
  nlohmann::json accuracy_test() override;
  std::optional<std::string> jpeg(web::Picture picture, int index) override;
  void sim_finger(const std::vector<web::FingerPoint>& points, bool hover) override;
  void settings_changed(const nlohmann::json& values) override { apply_settings(values); }
  bool setup_code_shown() override { return setup_code_shown_; }
  void setup_code_used() override;
  bool button_pressed_for_setup() override { return std::chrono::steady_clock::now().time_since_epoch().count() < button_presence_until_.load(); }
  // Cases and the instructor's words (daemon_case.cpp).
  void say(const std::string& text) override;
  nlohmann::json cases() override;
  nlohmann::json case_control(const std::string& action, const std::string& id, double speed) override;
  nlohmann::json case_state() override;
  std::optional<int64_t> running_session() override;

 private:
  Nanoseconds rig_now() { return board_devices_ ? board_devices_->clock().now() : SteadyClock().now(); }

  // The run (daemon.cpp). boot(): kExitOk, or why the daemon cannot start.
  int boot(std::unique_ptr<web::WebServer>& web);
  int main_loop();
  void shut_down(web::WebServer* web);
  void check_camera_health(std::chrono::steady_clock::time_point now, std::chrono::steady_clock::time_point loop_started);

  // The state and the devices (daemon_states.cpp).
  std::string boot_shell();
  Status mount(const std::string& name);
  void load_settings();
  void apply_settings(const nlohmann::json& values);
  std::string state_name() const;
  std::string state_reason() const;
  void show(const cv::Mat& picture);
  std::string certificate_footer() const;
  cv::Mat calibration_needed_picture() const;
  cv::Mat setup_picture() const;
  void report_error(const std::string& message);
  bool open_devices();
  void release_devices();
  void stop_training();
  bool enter();
  void on_training_event(const store::EventRecord& r);
  void publish_state();
  void refresh_status();

  // Boot's decision and the calibrations (daemon_calibration.cpp).
  std::pair<BootDecision, Result<LoadedCalibration>> decide(bool booting);
  Result<std::filesystem::path> cameras_for_calibration(bool redo);
  std::filesystem::path live_view_file() const { return state_ / "calibration-live.jpg"; }
  void start_calibration_child(const std::filesystem::path& cameras, bool live = false);
  void begin_recalibration(const std::string& by, const std::filesystem::path& cameras, bool live = false);
  bool finish_calibration();
  void recalibrate_on_button();
  // The button (daemon_web.cpp): held 2 s, it proves presence for the first password while
  // the setup code waits, and recalibrates otherwise; held through the start, it resets the
  // instructor password.
  void button_long_press();
  void reset_password_on_button();

  // The findings in force, from the panel or a case: the patient's, the status and the stream.
  Status apply_findings(const patient::Findings& findings, std::optional<double> blend_s = std::nullopt);

  // The running case, on the main loop (daemon_case.cpp).
  Result<CaseLibrary> case_library() const;  // the library's cases as their files are now
  void start_case_run(patient::Case c, double speed);
  void step_case();  // its triggers and its clock, after each training step
  void apply_case_actions(const std::vector<patient::CaseAction>& actions);
  void end_case(const std::string& why);
  void publish_case(bool to_stream = true);  // the web's snapshot, and the stream's "case" event

  // The accuracy test, on the main loop (daemon_accuracy.cpp).
  void show_accuracy_target();
  nlohmann::json accuracy_snapshot() const;
  void publish_accuracy();
  void step_accuracy_test();
  void finish_accuracy_test();
  static sim::Scenario finger_scenario(const std::vector<web::FingerPoint>& points, bool hover);

  DaemonOptions options_;
  Board board_;
  std::unique_ptr<store::Store> store_;
  std::optional<sim::Scenario> scenario_;
  std::filesystem::path state_, audio_folder_;
  Board mounted_board_;  // board_ with the mounted shell (a sim board's rig holds it)
  std::string tls_fingerprint_;  // the web's certificate, when it speaks HTTPS; set at boot
  std::string panel_address_;    // "https://NAME:PORT/", for the setup screen; set at boot
  std::string setup_code_;       // the first password's setup code while one is needed; main loop
  std::atomic<bool> setup_code_shown_{false};  // the projector shows it now (refresh_status)
  std::atomic<int64_t> button_presence_until_{0};  // steady-clock ns: the button was held for the first password
  web::WebServer* web_ = nullptr;  // the web panel, between boot and shut_down (none: not started)
  std::string shell_;  // written on the main loop, under shell_mutex_; read there without it
  std::mutex shell_mutex_;
  SystemdNotifier systemd_;
  std::chrono::steady_clock::time_point started_;

  BootDecision decision_;
  Result<LoadedCalibration> calibration_ = make_error("not loaded yet");
  std::optional<store::CalibrationRecord> active_record_;  // the store's active one, as decide() last read it
  bool entered_ = false;
  std::string degraded_, calibration_reason_;
  patient::Findings findings_;
  std::unique_ptr<BoardDevices> board_devices_;
  std::unique_ptr<patient::AudioSink> speaker_;  // the board's ALSA speaker; null for WAV files or none
  std::unique_ptr<TrainingMode> training_;
  std::future<Status> calibrating_;
  std::atomic<bool> cancel_calibration_{false};
  bool has_jig_ = false;  // the devices have a checkerboard jig: the cameras can be calibrated without a person
  std::string stored_cameras_;  // the camera calibration a recalibration keeps, as decide() last found it; empty: none
  std::vector<CameraHealth> health_;

  // Shared with the web's threads.
  MainLoopTasks tasks_;
  web::EventHub hub_;
  std::mutex status_mutex_;
  nlohmann::json status_ = nlohmann::json{{"state", "booting"}, {"reason", ""}};
  std::mutex progress_mutex_;
  nlohmann::json progress_ = nlohmann::json{{"running", false}, {"percent", 0}, {"step", ""}, {"result", nullptr}};
  std::mutex accuracy_mutex_;
  nlohmann::json accuracy_json_ = nlohmann::json{{"running", false}, {"done", 0}, {"total", 0}, {"results", nlohmann::json::array()}};
  std::mutex speech_mutex_;
  std::optional<std::string> speech_wav_;
  std::mutex pictures_mutex_;  // guards the two views below against the main loop replacing them
  TrainingMode* training_view_ = nullptr;
  BoardDevices* board_devices_view_ = nullptr;
  JpegCache projector_jpeg_;
  std::deque<JpegCache> camera_jpegs_{board_.cameras.size()};
  std::atomic<double> preview_fps_{4}, blend_s_{0.5};
  std::atomic<bool> idle_life_{true};
  std::atomic<int> jpeg_quality_{80};
  std::string published_state_, published_reason_;
  std::string last_error_;
  std::chrono::steady_clock::time_point last_error_at_;

  std::optional<patient::CaseRun> case_;
  std::vector<std::pair<std::string, std::string>> case_triggers_;  // (kind, what) seen in training's events, for the case
  nlohmann::json case_notes_ = nlohmann::json::array();            // the running case's notes so far
  std::mutex case_mutex_;
  nlohmann::json case_json_ = nlohmann::json{{"running", false}};  // the web's snapshot

  std::optional<AccuracyTest> accuracy_;
  double accuracy_noise_mm_ = 0;
  Nanoseconds accuracy_started_ = 0;
  std::mt19937 accuracy_rng_{7};
};

}  // namespace touchshell::app
