// touchshell calibrate cameras, touchshell eval calibration
#include <fmt/format.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "touchshell/calib/camera_capture.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/board.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {
namespace {

struct CameraOptions {
  std::string board;
  std::string images;
  std::string out;
  std::vector<int> squares;
  double square_mm = 0;
};

// Progress on the terminal: step, percent, elapsed.
calib::ProgressFn terminal_progress() {
  const auto start = std::chrono::steady_clock::now();
  return [start](const calib::Progress& p) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print(stderr, "\r[{:5.1f} s] {:3.0f}% {:<60}", elapsed, p.percent, p.step);
    if (p.percent >= 100) fmt::print(stderr, "\n");
  };
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int calibrate_cameras(const CameraOptions& o) {
  std::optional<Board> board;
  if (!o.board.empty()) {
    auto loaded = load_board(o.board);
    if (!loaded) {
      fmt::print(stderr, "{}\n", loaded.error().message);
      return kExitFailure;
    }
    board = std::move(*loaded);
  }
  CheckerboardSpec spec;
  if (board && board->sim) spec = {board->sim->jig.squares_x, board->sim->jig.squares_y, board->sim->jig.square_mm};
  if (!o.squares.empty()) {
    spec.squares_x = o.squares[0];
    spec.squares_y = o.squares[1];
  }
  if (o.square_mm > 0) spec.square_mm = o.square_mm;
  if (spec.squares_x < 3 || spec.squares_y < 3 || !(spec.square_mm > 0)) {
    fmt::print(stderr, "calibrate cameras: say the checkerboard with --squares X,Y and --square-mm "
                       "(a sim board's sim.jig gives them)\n");
    return kExitUsage;
  }

  const auto start = std::chrono::steady_clock::now();
  Result<std::vector<calib::CameraObservations>> observations = make_error("no input");
  SteppedClock clock;
  if (!o.images.empty()) {
    observations = calib::load_checkerboard_images(o.images, spec,
                                                   board ? board->cameras[0].name : std::string("camera"),
                                                   terminal_progress());
  } else if (board && board->sim) {
    auto rig = sim::Rig::create(*board, clock);
    if (!rig) {
      fmt::print(stderr, "{}\n", rig.error().message);
      return kExitFailure;
    }
    std::vector<CameraSource*> cameras;
    for (size_t i = 0; i < (*rig)->camera_count(); ++i) {
      cameras.push_back(&(*rig)->camera(i));
      if (auto s = cameras.back()->start(); !s) {
        fmt::print(stderr, "{}\n", s.error().message);
        return kExitFailure;
      }
    }
    observations = calib::capture_checkerboard(cameras, (*rig)->checkerboard_jig(), {}, terminal_progress());
  } else {
    fmt::print(stderr, "calibrate cameras: give --images DIR; live capture needs a sim board here (the real "
                       "camera backends are not built yet)\n");
    return kExitUsage;
  }
  if (!observations) {
    fmt::print(stderr, "{}\n", observations.error().message);
    return kExitFailure;
  }
  const double capture_s = seconds_since(start);
  const auto solve_start = std::chrono::steady_clock::now();
  auto calibration = calib::calibrate_cameras(*observations, spec, {});
  if (!calibration) {
    fmt::print(stderr, "{}\n", calibration.error().message);
    return kExitFailure;
  }
  const double solve_s = seconds_since(solve_start);
  if (auto s = calib::write_camera_files(*calibration, o.out); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitFailure;
  }
  nlohmann::json report = calib::camera_report(*calibration);
  report["checkerboard"] = {{"squares", {spec.squares_x, spec.squares_y}}, {"square_mm", spec.square_mm}};
  report["timings_s"] = {{"capture", capture_s}, {"camera_calibration", solve_s}};
  if (auto s = write_file_atomically(std::filesystem::path(o.out) / "report.json", report.dump(2) + "\n"); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitFailure;
  }
  for (const auto& c : calibration->cameras) {
    const auto& k = c.model.intrinsics();
    fmt::print("{}: RMS {:.3f} px (joint {:.3f} px), f = ({:.2f}, {:.2f}) px, c = ({:.2f}, {:.2f}) px\n", c.name,
               c.rms_px, c.joint_rms_px, k.fx, k.fy, k.cx, k.cy);
  }
  for (const auto& f : calibration->failures) fmt::print(stderr, "failed: {}\n", f);
  fmt::print("{}: cameras.json, camera_*.yml and report.json ({})\n", o.out, calibration->ok() ? "ok" : "FAILED");
  return calibration->ok() ? kExitOk : kExitFailure;
}

int eval_calibration(const std::string& board_path, const std::string& dir) {
  auto board = load_board(board_path);
  if (!board) {
    fmt::print(stderr, "{}\n", board.error().message);
    return kExitFailure;
  }
  if (!board->sim) {
    fmt::print(stderr, "{}: eval calibration needs a sim board (it compares with the simulator's truth)\n", board_path);
    return kExitUsage;
  }
  auto cameras = calib::read_cameras_json(std::filesystem::path(dir) / "cameras.json");
  if (!cameras) {
    fmt::print(stderr, "{}\n", cameras.error().message);
    return kExitFailure;
  }
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  if (!rig) {
    fmt::print(stderr, "{}\n", rig.error().message);
    return kExitFailure;
  }
  auto errors = eval::camera_errors(*cameras, (*rig)->truth());
  if (!errors) {
    fmt::print(stderr, "{}\n", errors.error().message);
    return kExitFailure;
  }
  nlohmann::json doc = {{"board", board->name}, {"cameras", nlohmann::json::array()}};
  for (const auto& e : *errors) {
    doc["cameras"].push_back({{"name", e.name}, {"focal_error_pct", e.focal_error_pct},
                              {"principal_point_error_px", e.principal_point_error_px},
                              {"rotation_error_deg", e.rotation_error_deg},
                              {"translation_error_mm", e.translation_error_mm}});
    fmt::print("{}: focal {:.3f} %, principal point {:.2f} px, rotation {:.4f} deg, translation {:.3f} mm\n",
               e.name, e.focal_error_pct, e.principal_point_error_px, e.rotation_error_deg, e.translation_error_mm);
  }
  if (auto s = write_file_atomically(std::filesystem::path(dir) / "truth.json", doc.dump(2) + "\n"); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void add_calibrate_commands(CLI::App& app, int& result) {
  CLI::App* calibrate = app.add_subcommand("calibrate", "Calibrate the box");
  calibrate->require_subcommand(1);
  auto o = std::make_shared<CameraOptions>();
  CLI::App* cameras = calibrate->add_subcommand(
      "cameras", "Checkerboard calibration of every camera (intrinsics) and of their poses (camera 0 is the origin)");
  cameras->add_option("--board", o->board, "the board (a sim board captures from its jig)");
  cameras->add_option("--images", o->images,
                      "a folder of photographs: DIR/<camera>/<view>.png for several cameras (same file name = same "
                      "board pose), or DIR/<view>.jpg for one");
  cameras->add_option("--squares", o->squares, "the checkerboard's squares across and down, e.g. --squares 10,7")
      ->expected(2)
      ->delimiter(',');
  cameras->add_option("--square-mm", o->square_mm, "the side of one square in mm");
  cameras->add_option("--out", o->out, "folder for cameras.json, camera_<name>.yml and report.json")->required();
  cameras->callback([o, &result] { result = calibrate_cameras(*o); });

  CLI::App* eval = app.add_subcommand("eval", "Evaluate against the simulator's truth (sim boards only)");
  eval->require_subcommand(1);
  auto board = std::make_shared<std::string>();
  auto dir = std::make_shared<std::string>();
  CLI::App* eval_cal = eval->add_subcommand("calibration", "Compare a calibration folder with the truth; writes truth.json there");
  eval_cal->add_option("--board", *board, "the sim board the calibration was made on")->required();
  eval_cal->add_option("--calibration", *dir, "the calibration folder (cameras.json)")->required();
  eval_cal->callback([board, dir, &result] { result = eval_calibration(*board, *dir); });
}

}  // namespace touchshell::cli
