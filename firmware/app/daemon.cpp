#include "touchshell/app/daemon.h"

#include <fmt/format.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <ctime>

#include <atomic>
#include <future>
#include <memory>
#include <thread>
#include <vector>

#include "board_devices.h"
#include "main_loop_tasks.h"
#include "touchshell/app/board_device_set.h"
#include "touchshell/app/calibration_run.h"
#include "touchshell/app/device_probe.h"
#include "touchshell/app/kms_projector.h"
#include "touchshell/app/button.h"
#include "touchshell/app/notify.h"
#include "touchshell/app/training.h"
#include "touchshell/app/accuracy_test.h"
#include "touchshell/patient/patient.h"
#include "touchshell/web/request.h"
#include "touchshell/web/server.h"
#include "touchshell/web/settings.h"
#include <deque>
#include <mutex>
#include <random>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include "touchshell/render/scene.h"
#include "touchshell/store/store.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/hw/alsa_output.h"
#include "touchshell/hw/hardware_devices.h"
#include "touchshell/sim/rig.h"
#include <opencv2/imgproc.hpp>
#include "touchshell/core/board.h"
#include "touchshell/core/build_info.h"
#include "touchshell/core/log.h"

namespace touchshell::app {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("daemon");
  return l;
}

// How long systemd's watchdog waits while the main loop loads a calibration (decide()) or
// enters its state (enter()): after a recalibration, on another shell, on a calibration
// made active from the panel. 2 s and 3.6 s on the sim board here; a web task waits 60 s.
constexpr std::chrono::seconds kLongStepWatchdog{60};

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}

// The patient's voice on the board's ALSA speaker.
class AlsaSpeaker final : public patient::AudioSink {
 public:
  explicit AlsaSpeaker(std::unique_ptr<hw::AlsaOutput> output) : output_(std::move(output)) {}
  Status play(const patient::Utterance& utterance, const std::string&) override { return output_->play(utterance.pcm, utterance.sample_rate); }

 private:
  std::unique_ptr<hw::AlsaOutput> output_;
};



// A camera delivers when it keeps up with a tenth of the best camera's rate (and at least
// one frame a second): on a loaded machine the cameras slow down, unevenly, while an
// unplugged one stops.
bool camera_delivers(const std::vector<CameraHealth>& health, size_t i) {
  double best = 0;
  for (const auto& h : health) best = std::max(best, h.fps);
  return i < health.size() && health[i].fps >= std::max(1.0, 0.1 * best);
}

std::string camera_problems(const std::vector<CameraHealth>& health) {
  std::string out;
  for (size_t i = 0; i < health.size(); ++i) {
    if (!camera_delivers(health, i)) out += fmt::format("{}camera {} delivers {:.1f} fps", out.empty() ? "" : "; ", health[i].name, health[i].fps);
  }
  return out;
}

nlohmann::json event_json(const store::EventRecord& r) {
  nlohmann::json j = r.detail.is_object() ? r.detail : nlohmann::json::object();
  j["region"] = r.region;
  j["mode"] = r.mode;
  j["t_s"] = static_cast<double>(r.t) / 1e9;
  if (r.kind == "touch" && j.contains("pro2") && j["pro2"].is_array() && j["pro2"].size() == 2) {
    j["u"] = j["pro2"][0];
    j["v"] = j["pro2"][1];
  }
  return j;
}

// The daemon: the state machine of DESIGN.md §5 on the main loop, and the web panel's
// Appliance.
class Daemon final : public web::Appliance {
 public:
  Daemon(const DaemonOptions& options, Board board, std::unique_ptr<store::Store> store, std::optional<sim::Scenario> scenario,
         std::filesystem::path state)
      : options_(options), board_(std::move(board)), store_(std::move(store)), scenario_(std::move(scenario)), state_(std::move(state)),
        mounted_board_(board_), shell_(board_.shells.front().name), systemd_(SystemdNotifier::from_environment()), started_(std::chrono::steady_clock::now()) {
    if (board_.audio.backend == AudioBackend::wav) {
      audio_folder_ = board_.audio.device.empty() ? state_ / "audio" : std::filesystem::path(board_.audio.device);
    }
    load_settings();
  }

  int run();

  // web::Appliance
  nlohmann::json status() override {
    std::lock_guard lock(status_mutex_);
    nlohmann::json s = status_;
    s["uptime_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    return s;
  }
  std::string shell() override {
    std::lock_guard lock(shell_mutex_);
    return shell_;
  }

  nlohmann::json shells() override {
    nlohmann::json list = nlohmann::json::array();
    for (const ShellProfile& p : board_.shells) {
      auto active = store_->active_calibration(p.name);
      list.push_back({{"name", p.name}, {"description", p.description},
                      {"active_calibration", active && *active ? nlohmann::json((*active)->id) : nlohmann::json()}});
    }
    return {{"mounted", shell()}, {"shells", list}};
  }

  nlohmann::json mount_shell(const std::string& name) override {
    return tasks_.run([&]() -> nlohmann::json {
      if (calibrating_.valid()) throw web::ApiError{409, "a calibration is running; wait for it to end"};
      if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
      // board_with_shell's error lists the board's shells.
      if (auto known = board_with_shell(board_, name); !known) throw web::ApiError{422, known.error().message, "name"};
      if (name != shell()) {
        logger().info("shell '{}' mounted from the panel (was '{}'); training restarts on its calibration, if it has one", name, shell());
        stop_training();
        release_devices();  // a sim board's rig holds the old shell
        if (auto s = mount(name); !s) throw web::ApiError{500, s.error().message};
        // Remembered for the next boot; a failed write only loses that.
        if (auto s = store_->set_setting("shell.mounted", name); !s) report_error(s.error().message);
        std::tie(decision_, calibration_) = decide(false);
        if (!enter()) throw web::ApiError{500, "the appliance could not restart; see its log"};
        refresh_status();
      }
      return shells();
    }, std::chrono::seconds(60));  // training restarts: the head is fitted anew
  }

  // The shell at boot: --shell, else the one last mounted from the panel (if the board still
  // has it), else the board's first.
  std::string boot_shell() {
    if (!options_.shell.empty()) return options_.shell;
    auto stored = store_->setting("shell.mounted");
    if (stored && *stored && (**stored).is_string()) {
      const std::string name = (**stored).get<std::string>();
      if (board_with_shell(board_, name)) return name;
      logger().warn("the shell last mounted, '{}', is not on this board any more; mounting '{}'", name, board_.shells.front().name);
    }
    return board_.shells.front().name;
  }

  // Makes `name` the mounted shell: its calibrations, and on a sim board the rig's shell.
  Status mount(const std::string& name) {
    auto mounted = board_with_shell(board_, name);
    if (!mounted) return mounted.error();
    mounted_board_ = std::move(*mounted);
    std::lock_guard lock(shell_mutex_);
    shell_ = name;
    return {};
  }
  bool simulated() override { return board_.sim.has_value(); }

  nlohmann::json set_findings(const nlohmann::json& request) override {
    return tasks_.run([&]() -> nlohmann::json {
      std::string key;
      auto findings = patient::findings_from_json(request, findings_, &key);
      if (!findings) throw web::ApiError{422, findings.error().message, key};
      if (!training_) throw web::ApiError{409, fmt::format("the patient is not running (the appliance is {})", state_name())};
      if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
      if (auto s = training_->set_findings(*findings); !s) throw web::ApiError{422, s.error().message};
      findings_ = *findings;
      const nlohmann::json j = patient::to_json(findings_);
      hub_.publish("findings", j);
      logger().info("findings from the panel: {}", j.dump());
      refresh_status();  // a status read after this reply has them
      return j;
    });
  }
  nlohmann::json responses() override {
    nlohmann::json actions = nlohmann::json::array();
    for (const char* a : {"happy", "surprise", "contempt", "anger", "close_eyes", "pupil_dilation", "brow_raise", "tongue_out"}) actions.push_back(a);
    nlohmann::json lines = nlohmann::json::array();
    for (const auto& [id, text] : patient::default_lines().named) lines.push_back({{"id", id}, {"text", text}});
    return {{"actions", actions}, {"lines", lines}};
  }
  void respond(const std::string& action, const std::string& line) override {
    tasks_.run([&]() -> nlohmann::json {
      if (!training_) throw web::ApiError{409, fmt::format("the patient is not running (the appliance is {})", state_name())};
      if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
      if (!action.empty() && !patient::action_from_string(action)) throw web::ApiError{422, fmt::format("no action '{}' (GET /api/responses lists them)", action), "action"};
      if (!line.empty() && !patient::default_lines().named.contains(line)) throw web::ApiError{422, fmt::format("no line '{}' (GET /api/responses lists them)", line), "line"};
      const Status s = action.empty() ? training_->respond_line(line) : training_->respond_action(action);
      if (!s) throw web::ApiError{409, s.error().message};
      return nullptr;
    });
  }
  std::optional<std::string> latest_speech_wav() override {
    std::lock_guard lock(speech_mutex_);
    return speech_wav_;
  }

  void start_calibration(bool redo_cameras, bool live_cameras) override {
    tasks_.run([&]() -> nlohmann::json {
      if (calibrating_.valid()) throw web::ApiError{409, "a calibration is already running"};
      if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
      // Live, someone holds the checkerboard: every board can, jig or not.
      auto cameras = live_cameras ? Result<std::filesystem::path>(std::filesystem::path()) : cameras_for_calibration(redo_cameras);
      if (!cameras) throw web::ApiError{409, cameras.error().message};
      logger().info("recalibration requested from the panel ({})", live_cameras     ? "the cameras too, live"
                                                                    : cameras->empty() ? "the cameras too"
                                                                                       : "keeping the cameras");
      begin_recalibration("panel", *cameras, live_cameras);
      return nullptr;
    });
  }
  nlohmann::json calibration_progress() override {
    std::lock_guard lock(progress_mutex_);
    return progress_;
  }
  nlohmann::json activate_calibration(std::optional<int64_t> id) override {
    return tasks_.run([&]() -> nlohmann::json {
      if (calibrating_.valid()) throw web::ApiError{409, "a calibration is running; wait for it to end"};
      if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
      const Status s = id ? store_->activate_calibration(*id) : store_->roll_back(shell_);
      if (!s) throw web::ApiError{409, s.error().message};
      auto [decision, loaded] = decide(false);
      const int64_t active = loaded ? loaded->id : 0;
      if (!training_ || !calibration_ || calibration_->id != active) {
        logger().info("calibration {} made active from the panel; training restarts on it", active);
        stop_training();
        decision_ = decision;
        calibration_ = std::move(loaded);
        if (!enter()) throw web::ApiError{500, "the appliance could not restart; see its log"};
      }
      refresh_status();
      return {{"active", active}};
    }, std::chrono::seconds(60));  // training restarts on it: the head is fitted anew
  }

  void start_accuracy_test(int targets, double aim_noise_mm) override {
    tasks_.run([&]() -> nlohmann::json {
      if (!training_ || !calibration_) throw web::ApiError{409, fmt::format("the accuracy test needs training mode (the appliance is {})", state_name())};
      if (accuracy_) throw web::ApiError{409, "an accuracy test is already running"};
      auto list = accuracy_targets(*calibration_->lut, targets);
      if (list.empty()) throw web::ApiError{409, "the calibration covers no projector pixel that two cameras see"};
      accuracy_noise_mm_ = aim_noise_mm;
      accuracy_started_ = store::wall_now();
      accuracy_.emplace(std::move(list), rig_now());
      logger().info("accuracy test: {} targets", accuracy_->total());
      show_accuracy_target();
      publish_accuracy();
      publish_state();
      return nullptr;
    });
  }
  void stop_accuracy_test() override {
    tasks_.run([&]() -> nlohmann::json {
      if (!accuracy_) throw web::ApiError{409, "no accuracy test is running"};
      accuracy_->stop();
      finish_accuracy_test();
      return nullptr;
    });
  }
  nlohmann::json accuracy_test() override {
    std::lock_guard lock(accuracy_mutex_);
    return accuracy_json_;
  }

  std::optional<std::string> jpeg(web::Picture picture, int index) override {
    const double fps = preview_fps_.load();
    const int quality = jpeg_quality_.load();
    if (picture == web::Picture::projector) {
      return projector_jpeg_.get(fps, quality, [this] {
        std::lock_guard lock(pictures_mutex_);
        return training_view_ ? training_view_->projector_picture() : (board_devices_view_ ? board_devices_view_->picture() : cv::Mat());
      });
    }
    if (picture == web::Picture::calibration_live) {
      // The child writes it whole (atomically) after every frame set it analyses.
      std::ifstream in(live_view_file(), std::ios::binary);
      if (!in) return std::nullopt;
      return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    if (index < 0 || static_cast<size_t>(index) >= board_.cameras.size()) return std::nullopt;
    return camera_jpegs_[static_cast<size_t>(index)].get(fps, quality, [this, index] {
      std::lock_guard lock(pictures_mutex_);
      return training_view_ ? training_view_->camera_picture(static_cast<size_t>(index)) : cv::Mat();
    });
  }

  void sim_finger(const std::vector<web::FingerPoint>& points, bool hover) override {
    tasks_.run([&]() -> nlohmann::json {
      if (!board_devices_ || !board_devices_->rig() || !training_) {
        throw web::ApiError{409, fmt::format("the sim finger needs a sim board in training mode (the appliance is {})", state_name())};
      }
      if (accuracy_) throw web::ApiError{409, "an accuracy test is running; its finger is busy"};
      if (auto s = board_devices_->rig()->set_scenario(finger_scenario(points, hover), rig_now() + 50'000'000); !s) {
        throw web::ApiError{422, s.error().message, "points"};
      }
      return nullptr;
    });
  }

  void settings_changed(const nlohmann::json& values) override { apply_settings(values); }

 private:
  Nanoseconds rig_now() { return board_devices_ ? board_devices_->clock().now() : SteadyClock().now(); }

  void load_settings() {
    auto stored = store_->setting("panel.settings");
    apply_settings(web::settings_with_defaults(stored && *stored ? **stored : nlohmann::json::object()));
  }
  void apply_settings(const nlohmann::json& values) {
    preview_fps_ = values.value("preview_fps", 4.0);
    jpeg_quality_ = values.value("jpeg_quality", 80);
    blend_s_ = values.value("blend_s", 0.5);
  }

  // Calibrating by itself is for the boot only (a first boot on a sim board): later, a shell
  // without a calibration (mounted from the panel, or after a failed calibration) waits for
  // the instructor to start one.
  std::pair<BootDecision, Result<LoadedCalibration>> decide(bool booting) {
    WatchdogStretch stretch(systemd_, kLongStepWatchdog);  // the table is loaded and checked
    auto active = store_->active_calibration(shell_);
    auto loaded = load_active_calibration(*store_, board_, shell_);
    const bool has_active = active && *active;
    // The status reads it a few times a second: kept here, not asked of the store each time.
    active_record_ = has_active ? std::optional<store::CalibrationRecord>(**active) : std::nullopt;
    const auto kept = stored_camera_calibration(*store_, shell_, state_);
    stored_cameras_ = kept ? kept->string() : std::string();
    const bool may_calibrate = booting && options_.first_boot_calibration;
    std::string cameras_missing;
    if (may_calibrate && !has_active) {
      if (auto cameras = cameras_for_calibration(false); !cameras) cameras_missing = cameras.error().message;
    }
    BootDecision d = decide_boot(has_active, loaded ? Status{} : Status(loaded.error()), may_calibrate, cameras_missing);
    return {d, std::move(loaded)};
  }

  // The cameras a calibration started now keeps (their folder), or empty when it calibrates
  // them on the board's jig: `redo` asks for that, and a box with no stored camera
  // calibration needs it. An error says why neither can be, and what to do.
  Result<std::filesystem::path> cameras_for_calibration(bool redo) {
    if (!redo) {
      if (auto kept = stored_camera_calibration(*store_, shell_, state_)) return *kept;
    }
    if (has_jig_) return std::filesystem::path();
    const std::string how = fmt::format("calibrate them live from the panel (hold the board file's calibration_target, a "
                                        "checkerboard or ChArUco board, in front of them), or photograph "
                                        "a checkerboard with every camera, run 'touchshell calibrate cameras --board {} "
                                        "--images DIR --squares X,Y --square-mm S --out {}', then calibrate "
                                        "(docs/calibrating-a-rig.md)",
                                        board_.source_file.string(), (state_ / "cameras").string());
    if (redo) return make_error("this board has no checkerboard jig to calibrate the cameras by itself: " + how);
    return make_error("the cameras are not calibrated: " + how);
  }

  std::filesystem::path live_view_file() const { return state_ / "calibration-live.jpg"; }

  std::string state_name() const {
    if (calibrating_.valid()) return "calibrating";
    if (accuracy_) return "accuracy_test";
    if (training_) return degraded_.empty() ? "training" : "degraded";
    if (decision_.state == BootState::calibration_needed && entered_) return "calibration_needed";
    return "booting";
  }
  std::string state_reason() const {
    const std::string s = state_name();
    if (s == "calibration_needed") return decision_.reason;
    if (s == "degraded") return degraded_;
    if (s == "calibrating") return calibration_reason_;
    return "";
  }

  void show(const cv::Mat& picture) {
    if (board_devices_) board_devices_->show(picture);
  }

  // An error for the log and the panel's event stream; the same message again within 5 s
  // is logged but not sent again (a step that fails 30 times a second).
  void report_error(const std::string& message) {
    logger().error("{}", message);
    const auto now = std::chrono::steady_clock::now();
    if (message == last_error_ && now - last_error_at_ < std::chrono::seconds(5)) return;
    last_error_ = message;
    last_error_at_ = now;
    hub_.publish("error", {{"message", message}});
  }

  // Calibrating: off the main loop, in a child process, while the loop keeps the watchdog fed.
  // `cameras`: the folder whose camera calibration is kept; empty: calibrate them too, live
  // when `live` (the guided capture's view is written to live_view_file() as it goes).
  void start_calibration_child(const std::filesystem::path& cameras, bool live = false) {
    const std::filesystem::path out = state_ / "calibrations" / fmt::format("{}", std::chrono::system_clock::now().time_since_epoch().count());
    {
      std::lock_guard lock(progress_mutex_);
      progress_ = {{"running", true}, {"percent", 0}, {"step", "starting"}, {"result", nullptr}, {"live", live}};
    }
    hub_.publish("progress", {{"percent", 0}, {"step", "starting"}});
    cancel_calibration_ = false;
    std::error_code ec;
    std::filesystem::remove(live_view_file(), ec);  // the last run's view is not this one's
    const CalibrationRequest request{find_tool(), board_.source_file, out, shell_, cameras, live, live ? live_view_file() : std::filesystem::path()};
    calibrating_ = std::async(std::launch::async, [this, request] {
      std::string last_step;
      int last_percent = -1;
      return calibrate_into_store(request, *store_, [&](const std::string& line) {
        const auto p = parse_calibration_progress(line);
        if (!p) {
          logger().info("calibration: {}", line);
          return;
        }
        const int percent = static_cast<int>(p->percent);
        if (percent == last_percent && p->step == last_step) return;
        if (p->step != last_step) {
          logger().info("calibration: {:.0f}% {}", p->percent, p->step);
          systemd_.status(fmt::format("calibrating: {:.0f}% {}", p->percent, p->step));
        }
        last_percent = percent;
        last_step = p->step;
        {
          std::lock_guard lock(progress_mutex_);
          progress_["percent"] = percent;
          progress_["step"] = p->step;
        }
        hub_.publish("progress", {{"percent", percent}, {"step", p->step}});
      }, &cancel_calibration_);
    });
  }

  // The cameras and the projector are the calibration's now: training pauses, and resumes
  // on the new calibration if it passes, on the old one if not.
  // The devices are the child's while it runs (a real camera, GPIO line or display opens in
  // one process at a time): they are closed here and opened again by enter() after.
  void begin_recalibration(const std::string& by, const std::filesystem::path& cameras, bool live = false) {
    systemd_.status("recalibrating (" + by + ")");
    calibration_reason_ = "recalibration requested from the " + by;
    stop_training();
    if (live) {
      show(render::status_picture(board_.projectors.front().resolution, "Calibrating the cameras",
                                  "Hold the checkerboard in front of the cameras and move it slowly; hold it still now and then.",
                                  "The panel shows what each camera sees and what is still missing."));
    } else {
      show(render::status_picture(board_.projectors.front().resolution, "Recalibrating", "Please keep your hands off the head.",
                                  "This takes about half a minute; the patient comes back after."));
    }
    release_devices();
    start_calibration_child(cameras, live);
    publish_state();
  }

  // Opens the board's devices if they are not open; false (reported) when they cannot.
  bool open_devices() {
    if (board_devices_) return true;
    auto opened = BoardDevices::open(mounted_board_);
    if (!opened) {
      report_error("the devices cannot start: " + opened.error().message);
      return false;
    }
    // Sensing's fixed exposure and gain (a V4L2 camera takes them when it opens).
    if (auto s = apply_camera_profiles((*opened)->devices().camera_sources(), mounted_board_.cameras, CameraMode::sensing); !s) {
      report_error("the cameras cannot be set up: " + s.error().message);
      return false;
    }
    board_devices_ = std::move(*opened);
    has_jig_ = board_devices_->devices().calibration_jig() != nullptr;
    std::lock_guard lock(pictures_mutex_);
    board_devices_view_ = board_devices_.get();
    return true;
  }
  void release_devices() {
    {
      std::lock_guard lock(pictures_mutex_);
      board_devices_view_ = nullptr;
    }
    board_devices_.reset();
  }

  void stop_training() {
    if (accuracy_) {
      accuracy_->stop();
      finish_accuracy_test();
    }
    {
      std::lock_guard lock(pictures_mutex_);
      training_view_ = nullptr;
    }
    if (training_) training_->stop();
    training_.reset();
  }

  // Enters the state boot decided (or the calibration ended in).
  bool enter() {
    WatchdogStretch stretch(systemd_, kLongStepWatchdog);  // the devices open, the head is fitted, training starts
    entered_ = true;
    degraded_.clear();
    if (!open_devices()) return false;
    if (decision_.state == BootState::training && calibration_) {
      board_devices_->stop_cameras();  // training's threads read them now
      TrainingOptions training_options;
      training_options.scenario = scenario_;
      scenario_.reset();  // played once
      training_options.audio_folder = audio_folder_;
      training_options.blend_s = blend_s_.load();
      training_options.on_event = [this](const store::EventRecord& r) { on_training_event(r); };
      training_options.rig = board_devices_->rig();
      training_options.audio = speaker_.get();
      auto started = TrainingMode::start(mounted_board_, board_devices_->devices(), *calibration_, *store_, shell_, training_options);
      if (started) {
        training_ = std::move(*started);
        if (findings_ != patient::Findings{}) {
          if (auto s = training_->set_findings(findings_); !s) report_error(s.error().message);
        }
        {
          std::lock_guard lock(pictures_mutex_);
          training_view_ = training_.get();
        }
        systemd_.ready(fmt::format("training on shell '{}' with calibration {}", shell_, calibration_->id));
        publish_state();
        return true;
      }
      decision_ = {BootState::calibration_needed, "training could not start: " + started.error().message};
      report_error(decision_.reason);
    }
    show(render::calibration_needed_picture(board_.projectors.front().resolution, decision_.reason));
    if (!board_devices_->running()) board_devices_->start();
    logger().warn("calibration needed: {}", decision_.reason);
    systemd_.ready("calibration needed: " + decision_.reason);
    publish_state();
    return true;
  }

  void on_training_event(const store::EventRecord& r) {
    nlohmann::json j = event_json(r);
    if (r.kind == "response_started" && training_) {
      if (auto speech = training_->latest_speech()) {
        std::lock_guard lock(speech_mutex_);
        speech_wav_ = std::move(speech->second);
      }
    }
    hub_.publish(r.kind, j);
  }

  void publish_state() {
    const std::string s = state_name(), reason = state_reason();
    if (s == published_state_ && reason == published_reason_) return;
    published_state_ = s;
    published_reason_ = reason;
    hub_.publish("state", {{"state", s}, {"reason", reason}});
    refresh_status();
  }

  // The status snapshot the web reads, rebuilt a few times a second on the main loop.
  void refresh_status() {
    nlohmann::json s;
    s["state"] = state_name();
    s["reason"] = state_reason();
    s["board"] = board_.name;
    s["sim"] = board_.sim.has_value();
    s["shell"] = shell_;
    s["shells"] = nlohmann::json::array();
    for (const ShellProfile& p : board_.shells) s["shells"].push_back(p.name);
    s["findings"] = patient::to_json(findings_);
    s["cameras"] = nlohmann::json::array();
    for (size_t i = 0; i < board_.cameras.size(); ++i) {
      const CameraHealth* h = i < health_.size() ? &health_[i] : nullptr;
      const double fps = h ? h->fps : 0;
      s["cameras"].push_back({{"name", board_.cameras[i].name}, {"fps", fps}, {"nominal_fps", board_.cameras[i].fps},
                              {"healthy", h != nullptr && camera_delivers(health_, i)}});
    }
    if (!board_.projectors.empty()) {
      const auto& p = board_.projectors.front();
      s["projector"] = {{"name", p.name}, {"width", p.resolution.width}, {"height", p.resolution.height}, {"refresh_hz", p.refresh_hz}};
    }
    s["calibration"] = nullptr;
    if (calibration_ && active_record_ && active_record_->id == calibration_->id) {
      nlohmann::json metrics = nlohmann::json::object();
      for (const auto& [k, v] : active_record_->metrics.items()) {
        if (v.is_primitive()) metrics[k] = v;  // the headline numbers; GET /api/calibrations has it all
      }
      s["calibration"] = {{"id", active_record_->id}, {"age_s", static_cast<double>(store::wall_now() - active_record_->created) / 1e9}, {"metrics", metrics}};
    }
    s["calibrating"] = calibration_progress();
    // What a recalibration keeps: the panel offers to calibrate the cameras again only with a
    // jig, and says what to do when there is neither.
    s["camera_calibration"] = {{"stored", !stored_cameras_.empty()}, {"folder", stored_cameras_}, {"jig", has_jig_}};
    {
      std::lock_guard lock(accuracy_mutex_);
      s["accuracy"] = {{"running", accuracy_json_.value("running", false)}, {"done", accuracy_json_.value("done", 0)}, {"total", accuracy_json_.value("total", 0)}};
    }
    if (training_) {
      const TrainingStats t = training_->stats();
      s["training"] = {{"frame_sets", t.frame_sets}, {"touches", t.touches}, {"answers", t.answers}, {"frames_drawn", t.rendered},
                       {"late_frames", t.late_frames}, {"sensing_fps", t.recent_fps}, {"latency_p50_ms", t.recent_p50_ms},
                       {"latency_p99_ms", t.recent_p99_ms}, {"set_spread_p50_ms", t.set_spread_p50_ms},
                       {"set_spread_p99_ms", t.set_spread_p99_ms}};
      s["speaking"] = training_->speaking();
    } else {
      s["training"] = nullptr;
      s["speaking"] = false;
    }
    std::lock_guard lock(status_mutex_);
    status_ = std::move(s);
  }

  // The accuracy test, on the main loop.
  void show_accuracy_target() {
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

  nlohmann::json accuracy_snapshot() const {
    nlohmann::json results = nlohmann::json::array();
    for (const auto& r : accuracy_->results()) results.push_back(r.to_json());
    nlohmann::json j{{"running", !accuracy_->done()}, {"done", accuracy_->results().size()}, {"total", accuracy_->total()},
                     {"results", results}, {"summary", accuracy_summary(accuracy_->results())}, {"run_id", nullptr}};
    if (const AccuracyTarget* t = accuracy_->current()) j["current"] = {t->pro2.x(), t->pro2.y()};
    return j;
  }
  void publish_accuracy() {
    nlohmann::json j = accuracy_snapshot();
    std::lock_guard lock(accuracy_mutex_);
    accuracy_json_ = std::move(j);
  }

  void step_accuracy_test() {
    for (const ProbeTouch& p : training_->take_probe_touches()) accuracy_->touched(p.t, p.pro2, p.gfx3);
    if (accuracy_->advance(rig_now())) {
      const AccuracyResult& r = accuracy_->results().back();
      hub_.publish("accuracy", r.to_json());
      logger().info("accuracy test: target {}/{} {}", accuracy_->results().size(), accuracy_->total(),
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
  void finish_accuracy_test() {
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
    logger().info("accuracy test done: {}", run["summary"].dump());
    hub_.publish("accuracy_done", accuracy_test());
    accuracy_.reset();
    publish_state();
  }

  // The sim finger's path for the panel's virtual finger: down onto the first point, along
  // the rest, up after the last (at least 0.3 s on the shell, so that sensing sees it).
  static sim::Scenario finger_scenario(const std::vector<web::FingerPoint>& points, bool hover) {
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

  DaemonOptions options_;
  Board board_;
  std::unique_ptr<store::Store> store_;
  std::optional<sim::Scenario> scenario_;
  std::filesystem::path state_, audio_folder_;
  Board mounted_board_;  // board_ with the mounted shell (a sim board's rig holds it)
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
  std::atomic<int> jpeg_quality_{80};
  std::string published_state_, published_reason_;
  std::string last_error_;
  std::chrono::steady_clock::time_point last_error_at_;

  std::optional<AccuracyTest> accuracy_;
  double accuracy_noise_mm_ = 0;
  Nanoseconds accuracy_started_ = 0;
  std::mt19937 accuracy_rng_{7};
};

int Daemon::run() {
  if (auto s = mount(boot_shell()); !s) {
    logger().error("{}", s.error().message);
    return kExitConfig;
  }
  logger().info("shell '{}' mounted", shell_);
  refresh_status();  // "booting", for a panel that asks before boot is done
  std::unique_ptr<web::WebServer> web;
  if (options_.web) {
    web::ServerOptions w;
    w.bind = board_.web.bind;
    w.port = options_.web_port.value_or(board_.web.port);
    w.panel_root = options_.web_root;
    auto started = web::WebServer::start(w, *this, *store_, hub_);
    if (!started) {
      logger().error("{} (the board's web address is {}:{})", started.error().message, board_.web.bind, board_.web.port);
      return kExitConfig;
    }
    web = std::move(*started);
    logger().info("web panel: http://{}:{}/", w.bind, web->port());
  }
  if (board_.audio.backend == AudioBackend::alsa) {
    // A speaker that will not open is reported, and the patient goes on silently: a box is
    // more use without its voice than not at all.
    if (auto opened = hw::AlsaOutput::open(board_.audio.device); opened) {
      speaker_ = std::make_unique<AlsaSpeaker>(std::move(*opened));
    } else {
      report_error(opened.error().message + "; the patient will be silent");
    }
  }
  // The devices open first: whether they have a jig decides if a first boot can calibrate
  // its cameras by itself.
  if (!open_devices()) return kExitConfig;
  auto [decision, calibration] = decide(true);
  decision_ = decision;
  calibration_ = std::move(calibration);
  logger().info("boot: {} ({})", to_string(decision_.state), decision_.reason);
  if (decision_.state == BootState::calibrating) {
    systemd_.ready("calibrating (first boot)");
    calibration_reason_ = "first boot: this shell has no calibration yet";
    auto cameras = cameras_for_calibration(false);  // decide() found them, or a jig
    release_devices();
    start_calibration_child(cameras ? *cameras : std::filesystem::path());
  } else if (!enter()) {
    return kExitConfig;
  }
  refresh_status();
  logger().info("running. Waiting for SIGTERM or SIGINT.");
  // A test hook: the main loop hangs after this many seconds, so that a test can see the
  // watchdog pings stop (systemd would then kill and restart the daemon).
  std::optional<double> stall_after_s;
  if (const char* stall = std::getenv("TOUCHSHELL_TEST_STALL_AFTER_S"); stall != nullptr) {
    stall_after_s = std::atof(stall);
    logger().warn("TOUCHSHELL_TEST_STALL_AFTER_S={}: the main loop will hang on purpose", *stall_after_s);
  }
  // The recalibrate button: a long press starts a field recalibration.
  LongPressButton long_press;
  double press_at_s = -1;  // a test hook: the sim button is held for 2.5 s from this time (negative: never)
  if (const char* press = std::getenv("TOUCHSHELL_TEST_PRESS_BUTTON_AT_S"); press != nullptr && board_.sim) press_at_s = std::atof(press);
  const auto button = [&]() -> GpioLine* {
    if (!board_devices_) return nullptr;
    return find_gpio_line(board_devices_->devices(), "recalibrate_button");
  };

  const sigset_t set = stop_signals();
  // --run-for, the test hooks and the degraded check count from here: the loop's start.
  const auto loop_started = std::chrono::steady_clock::now();
  auto last_report = loop_started, last_status = loop_started, last_health = loop_started;
  // The loop wakes 30 times a second (training's steps), or at the watchdog's ping interval
  // if that is shorter; it pings at that interval.
  const auto ping = systemd_.ping_interval();
  const long tick_ns = ping ? std::min<long>(33'000'000L, static_cast<long>(ping->count()) * 1000L) : 33'000'000L;
  auto last_ping = std::chrono::steady_clock::now() - std::chrono::hours(1);
  int exit_code = kExitOk;
  for (;;) {
    const auto woke = std::chrono::steady_clock::now();
    if (ping && woke - last_ping >= *ping) {
      systemd_.watchdog();
      last_ping = woke;
    }
    tasks_.drain();
    if (calibrating_.valid() && calibrating_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      const Status done = calibrating_.get();
      if (!done) report_error(done.error().message);
      // Passed: the new calibration is active. Failed: the old one still is (if any), and
      // training resumes on it.
      std::tie(decision_, calibration_) = decide(false);
      if (!done && decision_.state == BootState::calibration_needed) decision_.reason = done.error().message;
      if (!done && decision_.state == BootState::training) systemd_.status("training; the last recalibration failed: " + done.error().message);
      logger().info("after calibration: {} ({})", to_string(decision_.state), decision_.reason);
      nlohmann::json result = done ? nlohmann::json{{"ok", true}, {"id", calibration_ ? calibration_->id : 0}, {"message", ""}}
                                   : nlohmann::json{{"ok", false}, {"message", done.error().message}};
      {
        std::lock_guard lock(progress_mutex_);
        progress_["running"] = false;
        if (done) progress_["percent"] = 100;
        progress_["result"] = result;
      }
      hub_.publish("calibration_done", result);
      if (!enter()) {
        exit_code = kExitFailure;
        break;
      }
    }
    if (GpioLine* line = button(); line != nullptr) {
      const double since = std::chrono::duration<double>(woke - loop_started).count();
      if (press_at_s >= 0 && since >= press_at_s && since < press_at_s + 2.5) (void)line->set_active(true);
      if (press_at_s >= 0 && since >= press_at_s + 2.5) {
        (void)line->set_active(false);
        press_at_s = -1;
      }
      // Edge events carry the kernel's times (a libgpiod input); other lines are sampled.
      const Nanoseconds t = std::chrono::duration_cast<std::chrono::nanoseconds>(woke.time_since_epoch()).count();
      bool fired = false;
      if (line->has_edge_events()) {
        fired = long_press.edges(line->take_edges(), t);
      } else if (const auto level = line->is_active(); level) {
        fired = long_press.sample(*level, t);
      }
      // The button redoes the scan, the projector and the table: cameras do not move when a
      // shell is swapped or bumped.
      if (fired) {
        auto cameras = cameras_for_calibration(false);
        if (calibrating_.valid()) {
          logger().warn("the recalibrate button was held, but a calibration is already running");
        } else if (!cameras) {
          report_error("the recalibrate button was held, but " + cameras.error().message);
        } else {
          logger().info("recalibration requested by the button; training pauses until it ends ({})",
                        cameras->empty() ? "the cameras too: none are stored" : "keeping the cameras of " + cameras->string());
          begin_recalibration("button", *cameras);
        }
      }
    }
    if (training_) {
      if (auto st = training_->step(); !st) report_error("training: " + st.error().message);
      if (accuracy_) step_accuracy_test();
    }
    if (woke - last_health >= std::chrono::seconds(1)) {
      health_ = training_ ? training_->camera_health() : (board_devices_ ? board_devices_->health() : std::vector<CameraHealth>{});
      last_health = woke;
      // A camera that stopped delivering: sensing goes on with the rest, and the state says
      // which one.
      const std::string degraded = training_ && woke - loop_started > std::chrono::seconds(3) ? camera_problems(health_) : std::string();
      if (degraded != degraded_) {
        if (!degraded.empty()) logger().warn("degraded: {}", degraded);
        if (degraded.empty() && !degraded_.empty()) logger().info("every camera delivers again");
        degraded_ = degraded;
      }
    }
    if (woke - last_status >= std::chrono::milliseconds(250)) {
      refresh_status();
      last_status = woke;
    }
    publish_state();
    if (stall_after_s && std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_started).count() > *stall_after_s) {
      // Said on the notify socket too, so that a test can tell the pings before the hang
      // from any after it, however late a loaded machine ran the loop.
      logger().warn("TOUCHSHELL_TEST_STALL_AFTER_S: the main loop hangs now");
      systemd_.status("test hook: the main loop hangs now");
      for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
    }
    timespec tick{tick_ns / 1'000'000'000L, tick_ns % 1'000'000'000L};
    if (options_.run_for_s > 0) {
      const double left = options_.run_for_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_started).count();
      if (left <= 0) {
        logger().info("--run-for elapsed; stopping");
        break;
      }
      if (left < static_cast<double>(tick_ns) / 1e9) tick = {0, static_cast<long>(left * 1e9)};
    }
    const int signal = sigtimedwait(&set, nullptr, &tick);
    const auto now = std::chrono::steady_clock::now();
    if (board_devices_ && now - last_report >= std::chrono::seconds(5)) {
      board_devices_->report();
      if (training_) {
        const TrainingStats t = training_->stats();
        logger().info("training: {} frame sets, {} touches, {} answers, {} frames drawn ({} late)", t.frame_sets, t.touches, t.answers, t.rendered, t.late_frames);
      }
      last_report = now;
    }
    if (signal == SIGTERM || signal == SIGINT) {
      logger().info("{} received; stopping", signal == SIGTERM ? "SIGTERM" : "SIGINT");
      break;
    }
    if (signal < 0 && errno != EAGAIN && errno != EINTR) {
      logger().error("sigtimedwait failed: {}", std::strerror(errno));
      exit_code = kExitFailure;
      break;
    }
  }
  systemd_.stopping();
  tasks_.stop();
  if (web) web->stop();
  if (calibrating_.valid()) {
    logger().warn("stopping during a calibration: cancelling it (the old calibration stays active)");
    cancel_calibration_ = true;
    const Status ended = calibrating_.get();  // within about a second: the child is stopped
    logger().info("the calibration ended: {}", ended ? "it had just passed" : ended.error().message);
  }
  stop_training();
  {
    std::lock_guard lock(pictures_mutex_);
    board_devices_view_ = nullptr;
  }
  board_devices_.reset();
  logger().info("stopped cleanly");
  return exit_code;
}

}  // namespace

void block_stop_signals() {
  sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

int run_daemon(const DaemonOptions& options) {
  if (auto status = log::configure(options.log_levels); !status) {
    fmt::print(stderr, "touchshelld: {}\n", status.error().message);
    return kExitConfig;
  }
  logger().info("touchshelld {} starting with board {}", version(), options.board.string());
  for (const auto& backend : hardware_backends()) {
    logger().debug("backend {}: {}", backend.name, backend.built ? "built" : "not in this build");
  }
  auto board = load_board(options.board);
  if (!board) {
    // One problem per line, so that each names its file and field.
    logger().error("the board is invalid; not starting:\n{}", board.error().message);
    return kExitConfig;
  }
  logger().info("board '{}': {} camera(s), {} projector(s), {} GPIO line(s), storage {}", board->name, board->cameras.size(),
                board->projectors.size(), board->gpio.size(), board->storage.directory.string());
  const auto probes = probe_devices(*board, [](const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::exists(p, ec);
  });
  size_t available = 0;
  for (const auto& p : probes) {
    const bool ok = p.status == ProbeStatus::available;
    available += ok ? 1 : 0;
    logger().log(ok ? spdlog::level::info : spdlog::level::warn, "{} {} ({}): {}: {}", p.kind, p.name, p.backend, to_string(p.status), p.detail);
  }
  logger().info("{} of {} devices available", available, probes.size());
  // The store, and the shell's calibration.
  const std::filesystem::path state = options.state_dir.empty() ? board->storage.directory : options.state_dir;
  auto store = store::Store::open(state);
  if (!store) {
    logger().error("{}", store.error().message);
    return kExitFailure;
  }
  std::optional<sim::Scenario> scenario;
  if (!options.scenario.empty()) {
    auto loaded = sim::load_scenario(options.scenario);
    if (!loaded) {
      logger().error("{}", loaded.error().message);
      return kExitConfig;
    }
    scenario = std::move(*loaded);
  }
  Daemon daemon(options, std::move(*board), std::move(*store), std::move(scenario), state);
  return daemon.run();
}

}  // namespace touchshell::app
