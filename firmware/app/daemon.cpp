#include "touchshell/app/daemon.h"

#include <fmt/format.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>

#include "touchshell/app/device_probe.h"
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
  logger().info("{} of {} devices available; not there yet in this build: the simulated rig, "
                "calibration, touch sensing, rendering, the patient and the web panel. "
                "Waiting for SIGTERM or SIGINT.",
                available, probes.size());

  const sigset_t set = stop_signals();
  const auto started = std::chrono::steady_clock::now();
  for (;;) {
    // The main loop wakes once a second; later work (watchdog pings, health) hangs here.
    timespec tick{1, 0};
    if (options.run_for_s > 0) {
      const double left = options.run_for_s -
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      if (left <= 0) {
        logger().info("--run-for elapsed; stopping");
        break;
      }
      if (left < 1.0) tick = {0, static_cast<long>(left * 1e9)};
    }
    const int signal = sigtimedwait(&set, nullptr, &tick);
    if (signal == SIGTERM || signal == SIGINT) {
      logger().info("{} received; stopping", signal == SIGTERM ? "SIGTERM" : "SIGINT");
      break;
    }
    if (signal < 0 && errno != EAGAIN && errno != EINTR) {
      logger().error("sigtimedwait failed: {}", std::strerror(errno));
      return kExitFailure;
    }
  }
  logger().info("stopped cleanly");
  return kExitOk;
}

}  // namespace touchshell::app
