// The daemon, the panel's side (web::Appliance): the server's threads read snapshots under
// their locks, and every change is a task on the main loop (MainLoopTasks), which owns the
// devices, training and the store's calibrations.

#include <fmt/format.h>
#include <fstream>
#include <iterator>

#include "daemon_impl.h"
#include "touchshell/app/board_device_set.h"

namespace touchshell::app {

nlohmann::json Daemon::status() {
  std::lock_guard lock(status_mutex_);
  nlohmann::json s = status_;
  s["uptime_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  return s;
}

std::string Daemon::shell() {
  std::lock_guard lock(shell_mutex_);
  return shell_;
}

nlohmann::json Daemon::shells() {
  nlohmann::json list = nlohmann::json::array();
  for (const ShellProfile& p : board_.shells) {
    auto active = store_->active_calibration(p.name);
    list.push_back({{"name", p.name}, {"description", p.description},
                    {"active_calibration", active && *active ? nlohmann::json((*active)->id) : nlohmann::json()}});
  }
  return {{"mounted", shell()}, {"shells", list}};
}

nlohmann::json Daemon::mount_shell(const std::string& name) {
  return tasks_.run([&]() -> nlohmann::json {
    if (calibrating_.valid()) throw web::ApiError{409, "a calibration is running; wait for it to end"};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    // board_with_shell's error lists the board's shells.
    if (auto known = board_with_shell(board_, name); !known) throw web::ApiError{422, known.error().message, "name"};
    if (name != shell()) {
      daemon_log().info("shell '{}' mounted from the panel (was '{}'); training restarts on its calibration, if it has one", name, shell());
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

void Daemon::setup_code_used() {
  // The password is stored by now: a main loop too busy to take this down only leaves the
  // setup screen up until the next start, and must not fail the setup.
  try {
    tasks_.run([&]() -> nlohmann::json {
      setup_code_.clear();
      daemon_log().info("the first instructor password is set; the projector shows the patient again");
      if (training_) {
        training_->show_cover(cv::Mat());
      } else if (state_name() == "calibration_needed") {
        show(calibration_needed_picture());
      }
      refresh_status();
      return nullptr;
    });
  } catch (const web::ApiError& e) {
    daemon_log().warn("the setup screen stays on the projector until the next start: {}", e.message);
  }
}

void Daemon::button_long_press() {
  if (setup_code_.empty()) {
    recalibrate_on_button();
    return;
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::minutes(1);
  button_presence_until_ = until.time_since_epoch().count();
  daemon_log().warn("the button was held: for a minute, the first instructor password needs no setup code");
  refresh_status();
}

void Daemon::reset_password_on_button() {
  if (web_ == nullptr) {
    daemon_log().warn("the button was held through the start, but this box serves no panel: there is no password to reset");
    return;
  }
  auto code = web_->reset_instructor_password();
  if (!code) {
    report_error("the button was held through the start, but the instructor password could not be reset: " + code.error().message);
    return;
  }
  setup_code_ = *code;
  daemon_log().warn("the button was held through the start: the instructor password is reset{}",
                    code->empty() ? "; the panel asks for a new one" : fmt::format("; the new one needs the setup code {} (on the projector too)", *code));
  if (!setup_code_.empty()) {
    if (training_) {
      training_->show_cover(setup_picture());
    } else if (state_name() == "calibration_needed") {
      show(setup_picture());
    }  // calibrating: shown when it ends (enter())
  }
  refresh_status();
}

nlohmann::json Daemon::set_findings(const nlohmann::json& request) {
  return tasks_.run([&]() -> nlohmann::json {
    std::string key;
    auto findings = patient::findings_from_json(request, findings_, &key);
    if (!findings) throw web::ApiError{422, findings.error().message, key};
    if (!training_) throw web::ApiError{409, fmt::format("the patient is not running (the appliance is {})", state_name())};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    // The same findings again (a form sent twice) change nothing: no event in the session.
    if (*findings == findings_) return patient::to_json(findings_);
    if (auto s = apply_findings(*findings); !s) throw web::ApiError{422, s.error().message};
    daemon_log().info("findings from the panel: {}", patient::to_json(findings_).dump());
    return patient::to_json(findings_);
  });
}

Status Daemon::apply_findings(const patient::Findings& findings, std::optional<double> blend_s) {
  if (auto s = training_->set_findings(findings, blend_s); !s) return s;
  findings_ = findings;
  hub_.publish("findings", patient::to_json(findings_));
  refresh_status();  // a status read after this has them
  return {};
}

nlohmann::json Daemon::responses() {
  const nlohmann::json actions = patient::action_names();
  // The patient's lines now: a running case's own, else the defaults.
  const auto named = tasks_.run([&]() -> nlohmann::json { return nlohmann::json(training_ ? training_->lines().named : patient::default_lines().named); });
  nlohmann::json lines = nlohmann::json::array();
  for (const auto& [id, text] : named.items()) lines.push_back({{"id", id}, {"text", text}});
  nlohmann::json commands = nlohmann::json::array();
  for (const patient::ExamCommandInfo& c : patient::exam_commands()) commands.push_back({{"id", c.id}, {"text", c.words}});
  return {{"actions", actions}, {"lines", lines}, {"commands", commands}};
}

void Daemon::respond(const std::string& action, const std::string& line, const std::string& command) {
  tasks_.run([&]() -> nlohmann::json {
    if (!training_) throw web::ApiError{409, fmt::format("the patient is not running (the appliance is {})", state_name())};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    if (!action.empty() && !patient::action_from_string(action)) throw web::ApiError{422, fmt::format("no action '{}' (GET /api/responses lists them)", action), "action"};
    if (!line.empty() && !training_->lines().named.contains(line)) throw web::ApiError{422, fmt::format("no line '{}' (GET /api/responses lists them)", line), "line"};
    if (!command.empty() && !patient::exam_command_from_id(command)) {
      throw web::ApiError{422, fmt::format("no exam command '{}' (GET /api/responses lists them)", command), "command"};
    }
    const Status s = !action.empty() ? training_->respond_action(action) : !line.empty() ? training_->respond_line(line) : training_->respond_command(command);
    if (!s) throw web::ApiError{409, s.error().message};
    return nullptr;
  });
}

void Daemon::look_at(std::optional<std::pair<double, double>> pro2) {
  tasks_.run([&]() -> nlohmann::json {
    if (!training_) throw web::ApiError{409, fmt::format("the patient is not running (the appliance is {})", state_name())};
    const auto at = pro2 ? std::optional<Eigen::Vector2d>(Eigen::Vector2d(pro2->first, pro2->second)) : std::nullopt;
    if (auto s = training_->look_at(at); !s) throw web::ApiError{422, s.error().message, "u"};
    return nullptr;
  });
}

std::optional<std::string> Daemon::latest_speech_wav() {
  std::lock_guard lock(speech_mutex_);
  return speech_wav_;
}

void Daemon::start_calibration(bool redo_cameras, bool live_cameras) {
  tasks_.run([&]() -> nlohmann::json {
    if (calibrating_.valid()) throw web::ApiError{409, "a calibration is already running"};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    // Live, someone holds the checkerboard: every board can, jig or not.
    auto cameras = live_cameras ? Result<std::filesystem::path>(std::filesystem::path()) : cameras_for_calibration(redo_cameras);
    if (!cameras) throw web::ApiError{409, cameras.error().message};
    daemon_log().info("recalibration requested from the panel ({})", live_cameras     ? "the cameras too, live"
                                                                  : cameras->empty() ? "the cameras too"
                                                                                     : "keeping the cameras");
    begin_recalibration("panel", *cameras, live_cameras);
    return nullptr;
  });
}

nlohmann::json Daemon::calibration_progress() {
  std::lock_guard lock(progress_mutex_);
  return progress_;
}

nlohmann::json Daemon::activate_calibration(std::optional<int64_t> id) {
  return tasks_.run([&]() -> nlohmann::json {
    if (calibrating_.valid()) throw web::ApiError{409, "a calibration is running; wait for it to end"};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is running; stop it first"};
    const Status s = id ? store_->activate_calibration(*id) : store_->roll_back(shell_);
    if (!s) throw web::ApiError{409, s.error().message};
    auto [decision, loaded] = decide(false);
    const int64_t active = loaded ? loaded->id : 0;
    if (!training_ || !calibration_ || calibration_->id != active) {
      daemon_log().info("calibration {} made active from the panel; training restarts on it", active);
      stop_training();
      decision_ = decision;
      calibration_ = std::move(loaded);
      if (!enter()) throw web::ApiError{500, "the appliance could not restart; see its log"};
    }
    refresh_status();
    return {{"active", active}};
  }, std::chrono::seconds(60));  // training restarts on it: the head is fitted anew
}

void Daemon::start_accuracy_test(int targets, double aim_noise_mm) {
  tasks_.run([&]() -> nlohmann::json {
    if (!training_ || !calibration_) throw web::ApiError{409, fmt::format("the accuracy test needs training mode (the appliance is {})", state_name())};
    if (accuracy_) throw web::ApiError{409, "an accuracy test is already running"};
    if (case_) throw web::ApiError{409, fmt::format("case '{}' is running; end it first", case_->running().id)};
    auto list = accuracy_targets(training_->lookup_table(), targets);
    if (list.empty()) throw web::ApiError{409, "the calibration covers no projector pixel that two cameras see"};
    accuracy_noise_mm_ = aim_noise_mm;
    accuracy_started_ = store::wall_now();
    accuracy_.emplace(std::move(list), rig_now());
    daemon_log().info("accuracy test: {} targets", accuracy_->total());
    show_accuracy_target();
    publish_accuracy();
    publish_state();
    return nullptr;
  });
}

void Daemon::stop_accuracy_test() {
  tasks_.run([&]() -> nlohmann::json {
    if (!accuracy_) throw web::ApiError{409, "no accuracy test is running"};
    accuracy_->stop();
    finish_accuracy_test();
    return nullptr;
  });
}

nlohmann::json Daemon::accuracy_test() {
  std::lock_guard lock(accuracy_mutex_);
  return accuracy_json_;
}

std::optional<std::string> Daemon::jpeg(web::Picture picture, int index) {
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

void Daemon::sim_finger(const std::vector<web::FingerPoint>& points, bool hover) {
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

}  // namespace touchshell::app
