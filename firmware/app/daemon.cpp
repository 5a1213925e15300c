#include "touchshell/app/daemon.h"

#include <fmt/format.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <ctime>

#include <atomic>
#include <future>
#include <memory>
#include <thread>
#include <vector>

#include "touchshell/app/device_probe.h"
#include "touchshell/app/button.h"
#include "touchshell/app/notify.h"
#include "touchshell/app/training.h"
#include "touchshell/render/scene.h"
#include "touchshell/store/store.h"
#include "touchshell/devices/ir_mode.h"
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

sigset_t stop_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  return set;
}

// Frames per camera since the last report. Written by the capture threads, read by the main
// loop.
struct CaptureCounters {
  std::vector<std::atomic<uint64_t>> frames;
  std::vector<std::atomic<uint64_t>> dropped;
  explicit CaptureCounters(size_t n) : frames(n), dropped(n) {}
};

// Runs the simulated rig's cameras at their real rate, one capture thread per camera (the
// threads DESIGN.md §5 asks for), until stopped. Sensing will consume these frames.
class SimulatedDevices {
 public:
  static Result<std::unique_ptr<SimulatedDevices>> open(const Board& board) {
    auto devices = std::unique_ptr<SimulatedDevices>(new SimulatedDevices());
    auto rig = sim::Rig::create(board, devices->clock_);
    if (!rig) return rig.error();
    devices->rig_ = std::move(*rig);
    return devices;
  }

  sim::Rig& rig() { return *rig_; }

  // Without training: the cameras run at their rate anyway, counted (the health report).
  void start() {
    set_ir(true);
    counters_ = std::make_unique<CaptureCounters>(rig_->camera_count());
    window_start_ = std::chrono::steady_clock::now();
    for (size_t i = 0; i < rig_->camera_count(); ++i) {
      threads_.emplace_back([this, i] { capture(i); });
    }
  }

  // Called from the main loop every few seconds.
  // The frame rates since the cameras started or the last report.
  void report() {
    if (!counters_) return;
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - window_start_).count();
    window_start_ = now;
    for (size_t i = 0; i < rig_->camera_count(); ++i) {
      const uint64_t frames = counters_->frames[i].exchange(0);
      const uint64_t dropped = counters_->dropped[i].exchange(0);
      logger().info("camera {}: {:.1f} fps, {} dropped", rig_->camera(i).name(), frames / seconds, dropped);
    }
  }

  ~SimulatedDevices() {
    stop_ = true;
    for (auto& t : threads_) t.join();
    set_ir(false);  // safe levels: light off, filters out
  }
  // The projector's picture (the calibration-needed screen).
  void show(const cv::Mat& bgr) {
    cv::Mat grey;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    if (auto s = rig_->projector().show(grey); !s) logger().error("{}", s.error().message);
  }

 private:
  SimulatedDevices() = default;

  void set_ir(bool on) {
    if (auto status = set_ir_mode(rig_->gpio_lines(), on); !status) logger().error("{}", status.error().message);
  }

  // The capture thread of camera i.
  void capture(size_t i) {
    CameraSource& camera = rig_->camera(i);
    if (auto status = camera.start(); !status) {
      logger().error("{}", status.error().message);
      return;
    }
    uint64_t expected = 0;
    while (!stop_) {
      auto frame = camera.next_frame();
      if (!frame) {
        logger().error("{}", frame.error().message);
        return;
      }
      counters_->frames[i]++;
      if (frame->sequence > expected) counters_->dropped[i] += frame->sequence - expected;
      expected = frame->sequence + 1;
    }
    camera.stop();
  }

  SteadyClock clock_;
  std::unique_ptr<sim::Rig> rig_;
  std::unique_ptr<CaptureCounters> counters_;
  std::chrono::steady_clock::time_point window_start_;
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
};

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
  logger().info("board '{}': {} camera(s), {} projector(s), {} GPIO line(s), storage {}",
                board->name, board->cameras.size(), board->projectors.size(), board->gpio.size(),
                board->storage.directory.string());

  const auto probes = probe_devices(*board, [](const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::exists(p, ec);
  });
  size_t available = 0;
  for (const auto& p : probes) {
    const bool ok = p.status == ProbeStatus::available;
    available += ok ? 1 : 0;
    logger().log(ok ? spdlog::level::info : spdlog::level::warn, "{} {} ({}): {}: {}", p.kind,
                 p.name, p.backend, to_string(p.status), p.detail);
  }
  // The store, and the shell's calibration.
  const std::filesystem::path state = options.state_dir.empty() ? board->storage.directory : options.state_dir;
  auto store = store::Store::open(state);
  if (!store) {
    logger().error("{}", store.error().message);
    return kExitFailure;
  }
  const std::string shell = board->name;
  std::optional<sim::Scenario> scenario;
  if (!options.scenario.empty()) {
    auto loaded = sim::load_scenario(options.scenario);
    if (!loaded) {
      logger().error("{}", loaded.error().message);
      return kExitConfig;
    }
    scenario = std::move(*loaded);
  }
  SystemdNotifier systemd = SystemdNotifier::from_environment();
  const auto decide = [&] {
    auto active = (*store)->active_calibration(shell);
    auto loaded = load_active_calibration(**store, *board, shell);
    const bool has_active = active && *active;
    BootDecision d = decide_boot(has_active, loaded ? Status{} : Status(loaded.error()), board->sim.has_value() && options.first_boot_calibration);
    return std::pair{d, std::move(loaded)};
  };
  auto [decision, calibration] = decide();
  logger().info("boot: {} ({})", to_string(decision.state), decision.reason);
  // Calibrating: off the main loop, in a child process, while the loop keeps the watchdog fed.
  std::future<Status> calibrating;
  const auto start_calibration = [&] {
    const std::filesystem::path out = state / "calibrations" / fmt::format("{}", std::chrono::system_clock::now().time_since_epoch().count());
    calibrating = std::async(std::launch::async, [&, out] {
      return calibrate_into_store(find_tool(), board->source_file, out, **store, shell, [&](const std::string& line) {
        logger().info("calibration: {}", line);
        systemd.status("calibrating: " + line);
      });
    });
  };
  if (decision.state == BootState::calibrating) {
    systemd.ready("calibrating (first boot)");
    start_calibration();
  }

  std::unique_ptr<SimulatedDevices> simulated;
  std::unique_ptr<TrainingMode> training;
  TrainingOptions training_options;
  training_options.scenario = scenario;
  if (board->audio.backend == AudioBackend::wav) {
    training_options.audio_folder = board->audio.device.empty() ? state / "audio" : std::filesystem::path(board->audio.device);
  }
  // Enters the state boot decided (or the calibration ended in).
  const auto enter = [&]() -> bool {
    if (!board->sim) {
      systemd.ready("running; the real device backends are not built yet");
      return true;
    }
    if (!simulated) {
      auto opened = SimulatedDevices::open(*board);
      if (!opened) {
        logger().error("the simulated rig cannot start: {}", opened.error().message);
        return false;
      }
      simulated = std::move(*opened);
    }
    if (decision.state == BootState::training && calibration) {
      auto started = TrainingMode::start(*board, simulated->rig(), *calibration, **store, shell, training_options);
      if (started) {
        training = std::move(*started);
        systemd.ready(fmt::format("training on shell '{}' with calibration {}", shell, calibration->id));
        return true;
      }
      decision = {BootState::calibration_needed, "training could not start: " + started.error().message};
      logger().error("{}", decision.reason);
    }
    simulated->show(render::calibration_needed_picture(board->projectors.front().resolution, decision.reason));
    simulated->start();
    logger().warn("calibration needed: {}", decision.reason);
    systemd.ready("calibration needed: " + decision.reason);
    return true;
  };
  if (decision.state != BootState::calibrating && !enter()) return kExitConfig;
  logger().info("{} of {} devices available; not there yet in this build: the web panel and the real device backends. "
                "Waiting for SIGTERM or SIGINT.",
                available, probes.size());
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
  if (const char* press = std::getenv("TOUCHSHELL_TEST_PRESS_BUTTON_AT_S"); press != nullptr && board->sim) press_at_s = std::atof(press);
  const auto button = [&]() -> GpioLine* {
    if (!simulated) return nullptr;
    for (GpioLine* l : simulated->rig().gpio_lines()) {
      if (l->role() == "recalibrate_button") return l;
    }
    return nullptr;
  };

  const sigset_t set = stop_signals();
  const auto started = std::chrono::steady_clock::now();
  auto last_report = started;
  // The loop wakes 30 times a second (training's steps), or at the watchdog's ping interval
  // if that is shorter; it pings at that interval.
  const auto ping = systemd.ping_interval();
  const long tick_ns = ping ? std::min<long>(33'000'000L, static_cast<long>(ping->count()) * 1000L) : 33'000'000L;
  auto last_ping = std::chrono::steady_clock::now() - std::chrono::hours(1);
  int exit_code = kExitOk;
  for (;;) {
    const auto woke = std::chrono::steady_clock::now();
    if (ping && woke - last_ping >= *ping) {
      systemd.watchdog();
      last_ping = woke;
    }
    if (calibrating.valid() && calibrating.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      const Status done = calibrating.get();
      if (!done) logger().error("{}", done.error().message);
      // Passed: the new calibration is active. Failed: the old one still is (if any), and
      // training resumes on it.
      std::tie(decision, calibration) = decide();
      if (!done && decision.state == BootState::calibration_needed) decision.reason = done.error().message;
      if (!done && decision.state == BootState::training) systemd.status("training; the last recalibration failed: " + done.error().message);
      logger().info("after calibration: {} ({})", to_string(decision.state), decision.reason);
      if (!enter()) {
        exit_code = kExitFailure;
        break;
      }
    }
    if (GpioLine* line = button(); line != nullptr) {
      const double since = std::chrono::duration<double>(woke - started).count();
      if (press_at_s >= 0 && since >= press_at_s && since < press_at_s + 2.5) (void)line->set_active(true);
      if (press_at_s >= 0 && since >= press_at_s + 2.5) {
        (void)line->set_active(false);
        press_at_s = -1;
      }
      const auto level = line->is_active();
      const Nanoseconds t = std::chrono::duration_cast<std::chrono::nanoseconds>(woke.time_since_epoch()).count();
      if (level && long_press.sample(*level, t)) {
        if (calibrating.valid()) {
          logger().warn("the recalibrate button was held, but a calibration is already running");
        } else {
          // The calibration needs the cameras and the projector: training pauses, and resumes
          // on the new calibration if it passes, on the old one if not.
          logger().info("recalibration requested by the button; training pauses until it ends");
          systemd.status("recalibrating (button)");
          if (training) training->stop();
          training.reset();
          simulated->show(render::status_picture(board->projectors.front().resolution, "Recalibrating", "Please keep your hands off the head.",
                                                 "This takes about half a minute; the patient comes back after."));
          start_calibration();
        }
      }
    }
    if (training) {
      if (auto st = training->step(); !st) logger().error("training: {}", st.error().message);
    }
    if (stall_after_s && std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() > *stall_after_s) {
      for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
    }
    timespec tick{tick_ns / 1'000'000'000L, tick_ns % 1'000'000'000L};
    if (options.run_for_s > 0) {
      const double left = options.run_for_s -
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      if (left <= 0) {
        logger().info("--run-for elapsed; stopping");
        break;
      }
      if (left < static_cast<double>(tick_ns) / 1e9) tick = {0, static_cast<long>(left * 1e9)};
    }
    const int signal = sigtimedwait(&set, nullptr, &tick);
    const auto now = std::chrono::steady_clock::now();
    if (simulated && now - last_report >= std::chrono::seconds(5)) {
      simulated->report();
      if (training) {
        const TrainingStats t = training->stats();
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
      return kExitFailure;
    }
  }
  systemd.stopping();
  if (calibrating.valid()) {
    logger().warn("stopping during a calibration: waiting for it to end (the old calibration stays until a new one passes)");
    calibrating.wait();
  }
  if (training) training->stop();
  training.reset();
  simulated.reset();
  logger().info("stopped cleanly");
  return exit_code;
}

}  // namespace touchshell::app
