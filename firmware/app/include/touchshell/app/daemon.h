#pragma once
// touchshelld's life cycle. Called from main() on the main thread.

#include <filesystem>
#include <optional>
#include <string>

namespace touchshell::app {

// Exit codes, so that systemd and scripts can tell a bad configuration from a crash.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitConfig = 78;  // EX_CONFIG: the board file (or a flag) is invalid

struct DaemonOptions {
  std::filesystem::path board = "/etc/touchshell/board.json";
  std::string log_levels;  // "category:level,...", see touchshell/core/log.h
  // Stop after this many seconds even without a signal; 0 runs until SIGTERM/SIGINT.
  double run_for_s = 0;
  // The store's folder instead of the board's storage.directory.
  std::filesystem::path state_dir;
  // On a sim board without a calibration, calibrate at boot (the first boot).
  bool first_boot_calibration = true;
  // The shell mounted at boot, by its name in the board's shells; empty: the one last chosen
  // on the panel, else the board's first.
  std::string shell;
  // A sim board's scenario (docs/scenario.md): fingers played once training starts.
  std::filesystem::path scenario;
  // The web panel and API: the board's address, unless these say otherwise.
  bool web = true;
  std::optional<int> web_port;       // 0: any free port (tests read it from the log)
  std::filesystem::path web_root;    // the panel's files; empty: installed, else the source tree's web/
  std::filesystem::path cases_dir;   // the case library; empty: installed, else the source tree's cases/
};

// Loads and validates the board, probes its devices, opens the store, and boots: into
// training with the shell's active calibration, or, on a sim board's first boot, calibrates
// first, or shows "calibration needed" and says why. Runs until SIGTERM or SIGINT. SIGTERM and SIGINT must be blocked in every thread before this is called
// (block_stop_signals()), so that they are taken here and nowhere else.
int run_daemon(const DaemonOptions& options);

void block_stop_signals();

}  // namespace touchshell::app
