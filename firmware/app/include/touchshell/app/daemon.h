#pragma once
// touchshelld's life cycle. Called from main() on the main thread.

#include <filesystem>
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
};

// Loads and validates the board, probes its devices, logs what it found, then runs until
// SIGTERM or SIGINT. SIGTERM and SIGINT must be blocked in every thread before this is called
// (block_stop_signals()), so that they are taken here and nowhere else.
int run_daemon(const DaemonOptions& options);

void block_stop_signals();

}  // namespace touchshell::app
