// touchshell: the command-line tool for technicians and integrators.
#include <fmt/format.h>

#include "commands.h"
#include "touchshell/core/build_info.h"
#include "touchshell/core/log.h"

int main(int argc, char** argv) {
  int result = touchshell::cli::kExitOk;
  std::string log_levels;
  CLI::App app{"touchshell: calibrate, check and inspect a touchshell box. "
               "Run 'touchshell COMMAND --help' for a command's options."};
  app.set_version_flag("--version", std::string(touchshell::version()));
  app.require_subcommand(1);
  app.add_option("--log", log_levels,
                 "Log levels, e.g. 'debug' or 'mesh:debug' (TOUCHSHELL_LOG sets the same)");
  app.parse_complete_callback([&] {
    if (auto status = touchshell::log::configure(log_levels); !status) {
      throw CLI::ValidationError("--log", status.error().message);
    }
  });
  touchshell::cli::add_board_commands(app, result);
  touchshell::cli::add_cameras_commands(app, result);
  touchshell::cli::add_mesh_commands(app, result);
  touchshell::cli::add_sim_commands(app, result);
  touchshell::cli::add_calibrate_commands(app, result);
  touchshell::cli::add_lut_commands(app, result);
  touchshell::cli::add_sense_commands(app, result);
  touchshell::cli::add_render_commands(app, result);
  touchshell::cli::add_landmark_commands(app, result);
  touchshell::cli::add_patient_commands(app, result);
  touchshell::cli::add_case_commands(app, result);
  touchshell::cli::add_store_commands(app, result);
  touchshell::cli::add_record_commands(app, result);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? touchshell::cli::kExitOk : touchshell::cli::kExitUsage;
  }
  return result;
}
