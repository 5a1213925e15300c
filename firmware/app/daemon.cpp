// touchshelld's life cycle: the board, the store and the daemon made from them, its boot,
// the main loop and the stop. The rest of the daemon is in daemon_*.cpp (daemon_impl.h).

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <thread>

#include "daemon_impl.h"
#include "touchshell/app/board_device_set.h"
#include "touchshell/app/button.h"
#include "touchshell/app/device_probe.h"
#include "touchshell/app/test_hooks.h"
#include "touchshell/core/build_info.h"
#include "touchshell/hw/alsa_output.h"
#include "touchshell/hw/hardware_devices.h"
#include "touchshell/web/tls_identity.h"

namespace touchshell::app {
namespace {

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

}  // namespace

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

Daemon::Daemon(const DaemonOptions& options, Board board, std::unique_ptr<store::Store> store, std::optional<sim::Scenario> scenario,
               std::filesystem::path state)
    : options_(options), board_(std::move(board)), store_(std::move(store)), scenario_(std::move(scenario)), state_(std::move(state)),
      mounted_board_(board_), shell_(board_.shells.front().name), systemd_(SystemdNotifier::from_environment()), started_(std::chrono::steady_clock::now()) {
  if (board_.audio.backend == AudioBackend::wav) {
    audio_folder_ = board_.audio.device.empty() ? state_ / "audio" : std::filesystem::path(board_.audio.device);
  }
  load_settings();
}

int Daemon::run() {
  std::unique_ptr<web::WebServer> web;
  if (const int rc = boot(web); rc != kExitOk) return rc;
  const int exit_code = main_loop();
  shut_down(web.get());
  return exit_code;
}

int Daemon::boot(std::unique_ptr<web::WebServer>& web) {
  if (auto s = mount(boot_shell()); !s) {
    daemon_log().error("{}", s.error().message);
    return kExitConfig;
  }
  daemon_log().info("shell '{}' mounted", shell_);
  refresh_status();  // "booting", for a panel that asks before boot is done
  if (options_.web) {
    web::ServerOptions w;
    w.bind = board_.web.bind;
    w.port = options_.web_port.value_or(board_.web.port);
    w.panel_root = options_.web_root;
    w.host_names = board_.web.hosts;
    if (char name[256] = {}; gethostname(name, sizeof(name) - 1) == 0 && name[0] != '\0') {
      w.host_names.push_back(name);
      w.host_names.push_back(std::string(name) + ".local");  // as mDNS names it
    }
    const bool networked = web::reachable_from_network(w.bind);
    w.setup_needs_code = networked;
    if (board_.web.tls.value_or(networked)) {
      std::vector<std::string> addresses = {"127.0.0.1"};
      if (w.bind != "0.0.0.0" && w.bind != "::") addresses.push_back(w.bind);
      auto identity = web::load_or_make_tls_identity(state_ / "tls", w.host_names.empty() ? std::vector<std::string>{"touchshell"} : w.host_names,
                                                     addresses);
      if (!identity) {
        daemon_log().error("{}", identity.error().message);
        return kExitConfig;
      }
      daemon_log().warn("web: HTTPS with {} certificate; its SHA-256 fingerprint is {}", identity->made ? "a new" : "the box's",
                        identity->fingerprint);
      w.front.tls_certificate_pem = identity->certificate_pem;
      w.front.tls_key_pem = identity->key_pem;
      tls_fingerprint_ = identity->fingerprint;
    }
    auto started = web::WebServer::start(w, *this, *store_, hub_);
    if (!started) {
      daemon_log().error("{} (the board's web address is {}:{})", started.error().message, board_.web.bind, board_.web.port);
      return kExitConfig;
    }
    web = std::move(*started);
    web_ = web.get();
    const char* scheme = tls_fingerprint_.empty() ? "http" : "https";
    panel_address_ = fmt::format("{}://{}:{}/", scheme, w.host_names.empty() ? w.bind : w.host_names.back(), web->port());
    setup_code_ = web->setup_code();
    if (!setup_code_.empty()) {
      daemon_log().warn("web: the first instructor password needs the setup code {} (on the projector too); open {}", setup_code_, panel_address_);
    }
    refresh_status();  // with the web's TLS
    daemon_log().info("web panel: {}://{}:{}/", scheme, w.bind, web->port());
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
  daemon_log().info("boot: {} ({})", to_string(decision_.state), decision_.reason);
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
  daemon_log().info("running. Waiting for SIGTERM or SIGINT.");
  return kExitOk;
}

int Daemon::main_loop() {
  // A test hook (sim boards only): the main loop hangs after this many seconds, so that a
  // test can see the watchdog pings stop (systemd would then kill and restart the daemon).
  std::optional<double> stall_after_s;
  if (const auto stall = sim_test_hook("TOUCHSHELL_TEST_STALL_AFTER_S", board_.sim.has_value())) {
    stall_after_s = std::atof(stall->c_str());
    daemon_log().warn("TOUCHSHELL_TEST_STALL_AFTER_S={}: the main loop will hang on purpose", *stall_after_s);
  }
  // The recalibrate button: a long press starts a field recalibration (or proves presence
  // for the first password); held through the start, it resets the password.
  ButtonGestures gestures;
  bool button_level_read = false;  // a line with edge events: its level is read once first
  // Test hooks: the sim button is held from this time (negative: never) for 2.5 s, or for
  // TOUCHSHELL_TEST_HOLD_BUTTON_S.
  double press_at_s = -1, hold_s = 2.5;
  if (const auto press = sim_test_hook("TOUCHSHELL_TEST_PRESS_BUTTON_AT_S", board_.sim.has_value())) press_at_s = std::atof(press->c_str());
  if (const auto hold = sim_test_hook("TOUCHSHELL_TEST_HOLD_BUTTON_S", board_.sim.has_value())) hold_s = std::atof(hold->c_str());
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
  for (;;) {
    const auto woke = std::chrono::steady_clock::now();
    if (ping && woke - last_ping >= *ping) {
      systemd_.watchdog();
      last_ping = woke;
    }
    tasks_.drain();
    if (calibrating_.valid() && calibrating_.wait_for(std::chrono::seconds(0)) == std::future_status::ready && !finish_calibration()) {
      return kExitFailure;
    }
    if (GpioLine* line = button(); line != nullptr) {
      const double since = std::chrono::duration<double>(woke - loop_started).count();
      if (press_at_s >= 0 && since >= press_at_s && since < press_at_s + hold_s) (void)line->set_active(true);
      if (press_at_s >= 0 && since >= press_at_s + hold_s) {
        (void)line->set_active(false);
        press_at_s = -1;
      }
      // Edge events carry the kernel's times (a libgpiod input); other lines are sampled.
      const Nanoseconds t = std::chrono::duration_cast<std::chrono::nanoseconds>(woke.time_since_epoch()).count();
      ButtonAction action = ButtonAction::none;
      if (line->has_edge_events() && button_level_read) {
        action = gestures.edges(line->take_edges(), t);
      } else if (const auto level = line->is_active(); level) {
        action = gestures.sample(*level, t);
        button_level_read = true;
      }
      if (action == ButtonAction::long_press) button_long_press();
      if (action == ButtonAction::reset) reset_password_on_button();
    }
    if (training_) {
      training_->set_idle_life(idle_life_.load());  // a setting, changed from the web's threads
      if (auto st = training_->step(); !st) report_error("training: " + st.error().message);
      step_case();
      if (accuracy_) step_accuracy_test();
    }
    if (woke - last_health >= std::chrono::seconds(1)) {
      check_camera_health(woke, loop_started);
      last_health = woke;
    }
    if (woke - last_status >= std::chrono::milliseconds(250)) {
      refresh_status();
      if (case_) publish_case(false);  // the clock, for a status read
      last_status = woke;
    }
    publish_state();
    if (stall_after_s && std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_started).count() > *stall_after_s) {
      // Said on the notify socket too, so that a test can tell the pings before the hang
      // from any after it, however late a loaded machine ran the loop.
      daemon_log().warn("TOUCHSHELL_TEST_STALL_AFTER_S: the main loop hangs now");
      systemd_.status("test hook: the main loop hangs now");
      for (;;) std::this_thread::sleep_for(std::chrono::hours(1));
    }
    timespec tick{tick_ns / 1'000'000'000L, tick_ns % 1'000'000'000L};
    if (options_.run_for_s > 0) {
      const double left = options_.run_for_s - std::chrono::duration<double>(std::chrono::steady_clock::now() - loop_started).count();
      if (left <= 0) {
        daemon_log().info("--run-for elapsed; stopping");
        return kExitOk;
      }
      if (left < static_cast<double>(tick_ns) / 1e9) tick = {0, static_cast<long>(left * 1e9)};
    }
    const int signal = sigtimedwait(&set, nullptr, &tick);
    const auto now = std::chrono::steady_clock::now();
    if (board_devices_ && now - last_report >= std::chrono::seconds(5)) {
      board_devices_->report();
      if (training_) {
        const TrainingStats t = training_->stats();
        daemon_log().info("training: {} frame sets, {} touches, {} answers, {} frames drawn ({} late)", t.frame_sets, t.touches, t.answers,
                          t.rendered, t.late_frames);
      }
      last_report = now;
    }
    if (signal == SIGTERM || signal == SIGINT) {
      daemon_log().info("{} received; stopping", signal == SIGTERM ? "SIGTERM" : "SIGINT");
      return kExitOk;
    }
    if (signal < 0 && errno != EAGAIN && errno != EINTR) {
      daemon_log().error("sigtimedwait failed: {}", std::strerror(errno));
      return kExitFailure;
    }
  }
}

// A camera that stopped delivering: sensing goes on with the rest, and the state says which
// one (after the first 3 s of the loop, while the cameras start).
void Daemon::check_camera_health(std::chrono::steady_clock::time_point now, std::chrono::steady_clock::time_point loop_started) {
  health_ = training_ ? training_->camera_health() : (board_devices_ ? board_devices_->health() : std::vector<CameraHealth>{});
  const std::string degraded = training_ && now - loop_started > std::chrono::seconds(3) ? camera_problems(health_) : std::string();
  if (degraded != degraded_) {
    if (!degraded.empty()) daemon_log().warn("degraded: {}", degraded);
    if (degraded.empty() && !degraded_.empty()) daemon_log().info("every camera delivers again");
    degraded_ = degraded;
  }
}

void Daemon::shut_down(web::WebServer* web) {
  systemd_.stopping();
  tasks_.stop();
  web_ = nullptr;
  if (web) web->stop();
  if (calibrating_.valid()) {
    daemon_log().warn("stopping during a calibration: cancelling it (the old calibration stays active)");
    cancel_calibration_ = true;
    const Status ended = calibrating_.get();  // within about a second: the child is stopped
    daemon_log().info("the calibration ended: {}", ended ? "it had just passed" : ended.error().message);
  }
  stop_training();
  release_devices();
  daemon_log().info("stopped cleanly");
}

void block_stop_signals() {
  sigset_t set = stop_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

int run_daemon(const DaemonOptions& options) {
  if (auto status = log::configure(options.log_levels); !status) {
    fmt::print(stderr, "touchshelld: {}\n", status.error().message);
    return kExitConfig;
  }
  daemon_log().info("touchshelld {} starting with board {}", version(), options.board.string());
  for (const auto& backend : hardware_backends()) {
    daemon_log().debug("backend {}: {}", backend.name, backend.built ? "built" : "not in this build");
  }
  auto board = load_board(options.board);
  if (!board) {
    // One problem per line, so that each names its file and field.
    daemon_log().error("the board is invalid; not starting:\n{}", board.error().message);
    return kExitConfig;
  }
  daemon_log().info("board '{}': {} camera(s), {} projector(s), {} GPIO line(s), storage {}", board->name, board->cameras.size(),
                    board->projectors.size(), board->gpio.size(), board->storage.directory.string());
  const auto probes = probe_devices(*board, [](const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::exists(p, ec);
  });
  size_t available = 0;
  for (const auto& p : probes) {
    const bool ok = p.status == ProbeStatus::available;
    available += ok ? 1 : 0;
    daemon_log().log(ok ? spdlog::level::info : spdlog::level::warn, "{} {} ({}): {}: {}", p.kind, p.name, p.backend, to_string(p.status), p.detail);
  }
  daemon_log().info("{} of {} devices available", available, probes.size());
  // The store, and the shell's calibration.
  const std::filesystem::path state = options.state_dir.empty() ? board->storage.directory : options.state_dir;
  auto store = store::Store::open(state);
  if (!store) {
    daemon_log().error("{}", store.error().message);
    return kExitFailure;
  }
  std::optional<sim::Scenario> scenario;
  if (!options.scenario.empty()) {
    auto loaded = sim::load_scenario(options.scenario);
    if (!loaded) {
      daemon_log().error("{}", loaded.error().message);
      return kExitConfig;
    }
    scenario = std::move(*loaded);
  }
  Daemon daemon(options, std::move(*board), std::move(*store), std::move(scenario), state);
  return daemon.run();
}

}  // namespace touchshell::app
