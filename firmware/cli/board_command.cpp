// touchshell board check PATH
#include <fmt/format.h>

#include "commands.h"
#include "touchshell/core/board.h"

namespace touchshell::cli {

void add_board_commands(CLI::App& app, int& result) {
  CLI::App* board = app.add_subcommand("board", "Board files: what hardware a box has");
  board->require_subcommand(1);

  auto path = std::make_shared<std::string>();
  CLI::App* check = board->add_subcommand(
      "check", "Validate a board file and list what it describes. Exit 0 when valid, 1 with "
               "every problem listed (file: field: what is wrong) when not");
  check->add_option("PATH", *path, "board.json, or a board folder that holds one")->required();
  check->callback([path, &result] {
    auto loaded = load_board(*path);
    if (!loaded) {
      fmt::print(stderr, "{}\n", loaded.error().message);
      result = kExitFailure;
      return;
    }
    const Board& b = *loaded;
    fmt::print("{}: ok: board '{}'\n", b.source_file.string(), b.name);
    for (const auto& c : b.cameras) {
      fmt::print("  camera {}: {} {} {}x{} @ {} fps{}\n", c.name, to_string(c.backend),
                 c.device.empty() ? "-" : c.device, c.resolution.width, c.resolution.height, c.fps,
                 c.external_trigger ? ", triggered by camera_trigger" : "");
      for (CameraMode mode : {CameraMode::sensing, CameraMode::scan, CameraMode::checkerboard}) {
        const auto& profile = c.controls.of(mode);
        fmt::print("    {}: {}\n", to_string(mode),
                   profile ? fmt::format("exposure {:g} us, gain {}, auto off", profile->exposure_us,
                                         profile->gain ? fmt::format("{:g}", *profile->gain) : std::string("as it is"))
                           : std::string("as the camera has it (no profile)"));
      }
    }
    for (const auto& p : b.projectors) {
      fmt::print("  projector {}: {} {}x{} @ {} Hz\n", p.name, to_string(p.backend),
                 p.resolution.width, p.resolution.height, p.refresh_hz);
    }
    for (const auto& g : b.gpio) {
      fmt::print("  gpio {}: {} line {}{}\n", g.role, g.chip, g.line, g.active_low ? " (active low)" : "");
    }
    if (const auto& t = b.camera_trigger) {
      fmt::print("  camera trigger: {}{} pulsing {:g} us at {:g} Hz\n", to_string(t->backend),
                 t->backend == CameraTriggerBackend::pwm ? fmt::format(" {} channel {}", t->chip, t->channel) : std::string(), t->pulse_us,
                 b.camera_trigger_hz());
    }
    fmt::print("  audio: {}{}\n", to_string(b.audio.backend),
               b.audio.device.empty() ? "" : " " + b.audio.device);
    fmt::print("  web: {}:{}\n", b.web.bind, b.web.port);
    fmt::print("  storage: {}\n", b.storage.directory.string());
    if (b.calibration_target) fmt::print("  calibration target: {}\n", describe(*b.calibration_target));
    if (b.sim) fmt::print("  sim jig: {}\n", describe(b.sim->jig.board));
    std::string shells;
    for (const auto& shell : b.shells) shells += (shells.empty() ? "" : ", ") + shell.name;
    fmt::print("  shells: {} (the first is the default)\n", shells);
    if (b.sim) {
      fmt::print("  sim: shell {}{}, {} camera pose(s), {} IR illuminator(s), seed {}\n",
                 to_string(b.sim->shell.kind),
                 b.sim->shell.mesh.empty() ? "" : " " + b.sim->shell.mesh.string(),
                 b.sim->cameras.size(), b.sim->ir_illuminators.size(), b.sim->seed);
    }
    result = kExitOk;
  });
}

}  // namespace touchshell::cli
