// The daemon's calibrations: boot's decision on the stored one, a calibration run in a child
// process, and what follows its end.

#include <fmt/format.h>

#include "daemon_impl.h"
#include "touchshell/app/board_device_set.h"
#include "touchshell/core/process_usage.h"
#include "touchshell/render/scene.h"

namespace touchshell::app {

// Calibrating by itself is for the boot only (a first boot on a sim board): later, a shell
// without a calibration (mounted from the panel, or after a failed calibration) waits for
// the instructor to start one.
std::pair<BootDecision, Result<LoadedCalibration>> Daemon::decide(bool booting) {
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
Result<std::filesystem::path> Daemon::cameras_for_calibration(bool redo) {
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

// Calibrating: off the main loop, in a child process, while the loop keeps the watchdog fed.
// `cameras`: the folder whose camera calibration is kept; empty: calibrate them too, live
// when `live` (the guided capture's view is written to live_view_file() as it goes).
void Daemon::start_calibration_child(const std::filesystem::path& cameras, bool live) {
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
    const Status done = calibrate_into_store(request, *store_, [&](const std::string& line) {
      const auto p = parse_calibration_progress(line);
      if (!p) {
        daemon_log().info("calibration: {}", line);
        return;
      }
      const int percent = static_cast<int>(p->percent);
      if (percent == last_percent && p->step == last_step) return;
      if (p->step != last_step) {
        daemon_log().info("calibration: {:.0f}% {}", p->percent, p->step);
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
    // Each run adds tens of MB: the store and the folder keep only the last few.
    prune_calibrations(*store_, request.shell, request.out.parent_path());
    return done;
  });
}

// The cameras and the projector are the calibration's now: training pauses, and resumes
// on the new calibration if it passes, on the old one if not.
// The devices are the child's while it runs (a real camera, GPIO line or display opens in
// one process at a time): they are closed here and opened again by enter() after.
void Daemon::begin_recalibration(const std::string& by, const std::filesystem::path& cameras, bool live) {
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

// A calibration that ended (passed, failed or was cancelled): the decision again, the result
// for the panel, and the state entered; false when it cannot be.
bool Daemon::finish_calibration() {
  const Status done = calibrating_.get();
  if (!done) report_error(done.error().message);
  // Passed: the new calibration is active. Failed: the old one still is (if any), and
  // training resumes on it.
  std::tie(decision_, calibration_) = decide(false);
  if (!done && decision_.state == BootState::calibration_needed) decision_.reason = done.error().message;
  if (!done && decision_.state == BootState::training) systemd_.status("training; the last recalibration failed: " + done.error().message);
  daemon_log().info("after calibration: {} ({})", to_string(decision_.state), decision_.reason);
  nlohmann::json result = done ? nlohmann::json{{"ok", true}, {"id", calibration_ ? calibration_->id : 0}, {"message", ""}}
                               : nlohmann::json{{"ok", false}, {"message", done.error().message}};
  {
    std::lock_guard lock(progress_mutex_);
    progress_["running"] = false;
    if (done) progress_["percent"] = 100;
    progress_["result"] = result;
  }
  hub_.publish("calibration_done", result);
  const bool entered = enter();
  // The old table, its training and the child's pipes are freed now: without this, glibc
  // keeps their pages (tens of MB a recalibration, seen in the soak).
  return_free_memory();
  return entered;
}

// The recalibrate button was held: the scan, the projector and the table again. Cameras do
// not move when a shell is swapped or bumped, so theirs is kept.
void Daemon::recalibrate_on_button() {
  auto cameras = cameras_for_calibration(false);
  if (calibrating_.valid()) {
    daemon_log().warn("the recalibrate button was held, but a calibration is already running");
  } else if (!cameras) {
    report_error("the recalibrate button was held, but " + cameras.error().message);
  } else {
    daemon_log().info("recalibration requested by the button; training pauses until it ends ({})",
                      cameras->empty() ? "the cameras too: none are stored" : "keeping the cameras of " + cameras->string());
    begin_recalibration("button", *cameras);
  }
}

}  // namespace touchshell::app
