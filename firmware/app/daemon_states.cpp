// The daemon's state: which one it is in, entering it, the devices' life cycle, and the
// status snapshot the panel reads.

#include <fmt/format.h>

#include "daemon_impl.h"
#include "touchshell/app/board_device_set.h"
#include "touchshell/core/process_usage.h"
#include "touchshell/render/scene.h"
#include "touchshell/web/settings.h"

namespace touchshell::app {
namespace {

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

// "AB:CD:...": 95 characters, wider than the screen; in two halves the picture can wrap.
std::string split_fingerprint(const std::string& f) { return f.size() == 95 ? f.substr(0, 47) + " " + f.substr(48) : f; }

}  // namespace

// The shell at boot: --shell, else the one last mounted from the panel (if the board still
// has it), else the board's first.
std::string Daemon::boot_shell() {
  if (!options_.shell.empty()) return options_.shell;
  auto stored = store_->setting("shell.mounted");
  if (stored && *stored && (**stored).is_string()) {
    const std::string name = (**stored).get<std::string>();
    if (board_with_shell(board_, name)) return name;
    daemon_log().warn("the shell last mounted, '{}', is not on this board any more; mounting '{}'", name, board_.shells.front().name);
  }
  return board_.shells.front().name;
}

// Makes `name` the mounted shell: its calibrations, and on a sim board the rig's shell.
Status Daemon::mount(const std::string& name) {
  auto mounted = board_with_shell(board_, name);
  if (!mounted) return mounted.error();
  mounted_board_ = std::move(*mounted);
  std::lock_guard lock(shell_mutex_);
  shell_ = name;
  return {};
}

void Daemon::load_settings() {
  auto stored = store_->setting("panel.settings");
  apply_settings(web::settings_with_defaults(stored && *stored ? **stored : nlohmann::json::object()));
}

void Daemon::apply_settings(const nlohmann::json& values) {
  preview_fps_ = values.value("preview_fps", 4.0);
  jpeg_quality_ = values.value("jpeg_quality", 80);
  blend_s_ = values.value("blend_s", 0.5);
  idle_life_ = values.value("idle_life", 1) != 0;
}

std::string Daemon::state_name() const {
  if (calibrating_.valid()) return "calibrating";
  if (accuracy_) return "accuracy_test";
  if (training_) return degraded_.empty() ? "training" : "degraded";
  if (decision_.state == BootState::calibration_needed && entered_) return "calibration_needed";
  return "booting";
}

std::string Daemon::state_reason() const {
  const std::string s = state_name();
  if (s == "calibration_needed") return decision_.reason;
  if (s == "degraded") return degraded_;
  if (s == "calibrating") return calibration_reason_;
  return "";
}

// The web certificate's fingerprint is on both screens for the instructor to check once
// against the browser's (docs/api.md, "Security").
std::string Daemon::certificate_footer() const {
  return tls_fingerprint_.empty() ? "" : "Panel certificate SHA-256 " + split_fingerprint(tls_fingerprint_);
}

cv::Mat Daemon::calibration_needed_picture() const {
  return render::calibration_needed_picture(board_.projectors.front().resolution, decision_.reason, certificate_footer());
}

// Until the first password is set on a box on the network, this is on the projector
// instead of the face or the "calibration needed" screen.
cv::Mat Daemon::setup_picture() const {
  return render::status_picture(board_.projectors.front().resolution, "Set up this box",
                                fmt::format("Open the control panel at {} and enter the setup code {}", panel_address_, setup_code_),
                                "Or hold the box's button for 2 s, then set the password within a minute. A new code comes at every start.",
                                certificate_footer());
}

void Daemon::show(const cv::Mat& picture) {
  if (board_devices_) board_devices_->show(picture);
}

// An error for the log and the panel's event stream; the same message again within 5 s
// is logged but not sent again (a step that fails 30 times a second).
void Daemon::report_error(const std::string& message) {
  daemon_log().error("{}", message);
  const auto now = std::chrono::steady_clock::now();
  if (message == last_error_ && now - last_error_at_ < std::chrono::seconds(5)) return;
  last_error_ = message;
  last_error_at_ = now;
  hub_.publish("error", {{"message", message}});
}

// Opens the board's devices if they are not open; false (reported) when they cannot.
bool Daemon::open_devices() {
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

void Daemon::release_devices() {
  {
    std::lock_guard lock(pictures_mutex_);
    board_devices_view_ = nullptr;
  }
  board_devices_.reset();
}

void Daemon::stop_training() {
  if (accuracy_) {
    accuracy_->stop();
    finish_accuracy_test();
  }
  end_case("training stopped");
  {
    std::lock_guard lock(pictures_mutex_);
    training_view_ = nullptr;
  }
  if (training_) training_->stop();
  training_.reset();
}

// Enters the state boot decided (or the calibration ended in).
bool Daemon::enter() {
  WatchdogStretch stretch(systemd_, kLongStepWatchdog);  // the devices open, the head is fitted, training starts
  entered_ = true;
  degraded_.clear();
  if (!open_devices()) return false;
  if (decision_.state == BootState::training && calibration_ && !calibration_->lut) {
    std::tie(decision_, calibration_) = decide(false);  // its table was let go when training last started
  }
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
      // Training holds its own table (the regions baked in) and has fitted the head: the
      // loaded table (37 MB on the sim board) and surface wait for nobody until the next load.
      calibration_->lut.reset();
      calibration_->surface = TriangleMesh();
      if (findings_ != patient::Findings{}) {
        if (auto s = training_->set_findings(findings_); !s) report_error(s.error().message);
      }
      {
        std::lock_guard lock(pictures_mutex_);
        training_view_ = training_.get();
      }
      if (!setup_code_.empty()) training_->show_cover(setup_picture());
      systemd_.ready(fmt::format("training on shell '{}' with calibration {}", shell_, calibration_->id));
      publish_state();
      return true;
    }
    decision_ = {BootState::calibration_needed, "training could not start: " + started.error().message};
    report_error(decision_.reason);
  }
  show(setup_code_.empty() ? calibration_needed_picture() : setup_picture());
  if (!board_devices_->running()) board_devices_->start();
  daemon_log().warn("calibration needed: {}", decision_.reason);
  systemd_.ready("calibration needed: " + decision_.reason);
  publish_state();
  return true;
}

void Daemon::on_training_event(const store::EventRecord& r) {
  nlohmann::json j = event_json(r);
  if (r.kind == "response_started" && training_) {
    if (auto speech = training_->latest_speech()) {
      std::lock_guard lock(speech_mutex_);
      speech_wav_ = std::move(speech->second);
    }
  }
  // A case's own records are not streamed: its "case" event is the whole state (publish_case).
  if (r.kind != "case") hub_.publish(r.kind, j);
  // A running case's triggers, taken after this step (its steps change the patient).
  if (case_ && (r.kind == "touched" || r.kind == "command")) {
    case_triggers_.emplace_back(r.kind, r.kind == "touched" ? r.region : r.detail.value("text", ""));
  }
}

void Daemon::publish_state() {
  const std::string s = state_name(), reason = state_reason();
  if (s == published_state_ && reason == published_reason_) return;
  published_state_ = s;
  published_reason_ = reason;
  hub_.publish("state", {{"state", s}, {"reason", reason}});
  refresh_status();
}

// The status snapshot the web reads, rebuilt a few times a second on the main loop.
void Daemon::refresh_status() {
  nlohmann::json s;
  s["state"] = state_name();
  s["reason"] = state_reason();
  s["board"] = board_.name;
  s["sim"] = board_.sim.has_value();
  s["web"] = {{"tls", !tls_fingerprint_.empty()}, {"certificate_sha256", tls_fingerprint_}, {"setup_code_needed", !setup_code_.empty()}};
  s["process"] = nullptr;
  if (const auto usage = process_usage()) {
    s["process"] = {{"resident_mb", usage->resident_mb}, {"resident_anon_mb", usage->resident_anon_mb},
                    {"resident_file_mb", usage->resident_file_mb}, {"heap_in_use_mb", usage->heap_in_use_mb},
                    {"heap_free_mb", usage->heap_free_mb}, {"allocator", usage->allocator}, {"threads", usage->threads}, {"open_files", usage->open_files}};
  }
  {
    const std::string st = state_name();
    setup_code_shown_ = !setup_code_.empty() && (st == "training" || st == "degraded" || st == "calibration_needed");
  }
  s["shell"] = shell_;
  s["shells"] = nlohmann::json::array();
  for (const ShellProfile& p : board_.shells) s["shells"].push_back(p.name);
  s["findings"] = patient::to_json(findings_);
  s["consistency"] = patient::to_json(patient::check_consistency(findings_));  // the lesion the findings imply, and what does not fit it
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

}  // namespace touchshell::app
