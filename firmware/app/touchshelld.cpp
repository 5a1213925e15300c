// touchshelld: the appliance daemon.
#include <CLI/CLI.hpp>

#include "touchshell/app/daemon.h"
#include "touchshell/core/build_info.h"
#include "touchshell/core/log.h"

int main(int argc, char** argv) {
  // Before any thread exists, so that every thread inherits the mask (see run_daemon).
  touchshell::app::block_stop_signals();

  touchshell::app::DaemonOptions options;
  std::string categories;
  for (auto c : touchshell::log::known_categories()) categories += (categories.empty() ? "" : ", ") + std::string(c);

  CLI::App cli{"touchshelld: the touchshell appliance daemon. Loads a board, opens its devices and its "
               "store, boots into training with the shell's calibration (calibrating first on a sim board's "
               "first boot), and runs until SIGTERM or SIGINT."};
  cli.set_version_flag("--version", std::string(touchshell::version()));
  cli.add_option("--board", options.board,
                 "Board file (board.json) or board folder to run on")
      ->capture_default_str();
  cli.add_option("--log", options.log_levels,
                 "Log levels, e.g. 'debug' or 'board:debug,daemon:trace'. Levels: trace, debug, "
                 "info, warn, error, critical, off. Categories: " + categories +
                 ". TOUCHSHELL_LOG sets the same; this flag wins.");
  cli.add_option("--run-for", options.run_for_s,
                 "Stop by itself after this many seconds (0: run until a signal)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cli.add_option("--state-dir", options.state_dir, "The store's folder (calibrations, sessions, settings) instead of the board's storage.directory");
  cli.add_option("--first-boot-calibration", options.first_boot_calibration,
                 "On a sim board with no calibration, calibrate at boot (true) or show 'calibration needed' (false)")
      ->capture_default_str();
  cli.add_option("--shell", options.shell, "The shell mounted at boot, by its name in the board's shells (default: the one last chosen on the panel, else the first)");
  cli.add_option("--scenario", options.scenario, "A sim board's scenario (fingers), played once training starts (docs/scenario.md)");
  std::optional<int> web_port;
  cli.add_option("--web-port", web_port, "Serve the panel on this port instead of the board's web.port (0: any free port; the log says which)")
      ->check(CLI::Range(0, 65535));
  cli.add_option("--cases", options.cases_dir, "The case library's folder (default: /usr/share/touchshell/cases if installed, else the source tree's cases/)");
  cli.add_option("--web-root", options.web_root, "The panel's files (default: /usr/share/touchshell/web if installed, else the source tree's web/)");
  bool no_web = false;
  cli.add_flag("--no-web", no_web, "Run without the web panel and API");
  try {
    cli.parse(argc, argv);
    options.web_port = web_port;
    options.web = !no_web;
  } catch (const CLI::ParseError& e) {
    const int code = cli.exit(e);
    return code == 0 ? 0 : touchshell::app::kExitConfig;
  }
  return touchshell::app::run_daemon(options);
}
