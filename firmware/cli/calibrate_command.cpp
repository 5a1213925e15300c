// touchshell calibrate: the cameras, the scan (calibrate_scan.cpp), the projector and the
// lookup table, on any board's devices, or from photographs and saved captures.
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "board_devices.h"
#include "calibrate_stages.h"
#include "commands.h"
#include "touchshell/calib/camera_capture.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/board.h"

namespace touchshell::cli {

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

Result<CheckerboardSpec> calibration_board_of(const CameraOptions& o, const Board* board) {
  CheckerboardSpec spec;
  if (!o.squares.empty()) {
    spec = {o.squares[0], o.squares[1], o.square_mm};
    spec.pattern = board_pattern(o.pattern).value_or(BoardPattern::checkerboard);
    if (spec.charuco()) {
      if (!(o.marker_mm > 0)) return make_error("--pattern charuco needs --marker-mm, the side of a marker as printed");
      spec.marker_mm = o.marker_mm;
      spec.dictionary = o.dictionary;
    }
    if (auto s = check(spec); !s) return make_error(fmt::format("--squares {},{} --square-mm {}: {}", spec.squares_x, spec.squares_y, spec.square_mm, s.error().message));
    return spec;
  }
  if (o.pattern != "checkerboard" || o.marker_mm > 0) return make_error("--pattern and --marker-mm describe the board given with --squares X,Y");
  if (board != nullptr && board->calibration_target) return *board->calibration_target;
  return spec;
}

int calibrate_cameras(const CameraOptions& o) {
  std::optional<Board> board;
  if (!o.board.empty()) {
    auto loaded = load_board(o.board);
    if (print_if_failed(loaded)) return kExitFailure;
    board = std::move(*loaded);
  }
  // Photographs: the person says which board they photographed. From the jig: the jig
  // device says. Live: the person says, or the bench jig that moves it.
  auto spec_given = calibration_board_of(o, board ? &*board : nullptr);
  if (!spec_given) {
    fmt::print(stderr, "calibrate cameras: {}\n", spec_given.error().message);
    return kExitUsage;
  }
  CheckerboardSpec spec = *spec_given;
  const auto start = std::chrono::steady_clock::now();
  Result<std::vector<calib::CameraObservations>> observations = make_error("no input");
  nlohmann::json live_report;
  if (o.live) {
    if (!board || !o.images.empty()) {
      fmt::print(stderr, "calibrate cameras --live: give --board (its cameras), not --images\n");
      return kExitUsage;
    }
    observations = capture_cameras_live(*board, o, spec, live_report);
  } else if (!o.images.empty()) {
    if (spec.squares_x == 0) {
      fmt::print(stderr, "calibrate cameras: say which board the photographs show with --squares X,Y and --square-mm "
                         "(and --pattern charuco --marker-mm M for a ChArUco board)\n");
      return kExitUsage;
    }
    observations = calib::load_checkerboard_images(o.images, spec,
                                                   board ? board->cameras[0].name : std::string("camera"),
                                                   terminal_progress());
  } else if (board) {
    SteppedClock clock;  // a sim board's; real devices keep their own steady clock
    auto devices = open_board_devices(*board, clock, ProjectorUse::none);
    if (print_if_failed(devices)) return kExitFailure;
    CheckerboardJig* jig = devices->devices->calibration_jig();
    if (jig == nullptr) {
      fmt::print(stderr, "calibrate cameras: board {} has no checkerboard jig that moves by itself; hold a checkerboard "
                         "or a ChArUco board in front of the cameras with --live (the board file's calibration_target, "
                         "or --squares X,Y --square-mm S), or photograph one with every "
                         "camera (DIR/<camera>/<view>.png, the same file name for the same pose) and give --images DIR "
                         "--squares X,Y --square-mm S (docs/calibrating-a-rig.md)\n",
                 board->name);
      return kExitUsage;
    }
    spec = jig->spec();
    const std::vector<CameraSource*> sources = devices->devices->camera_sources();
    if (auto s = start_cameras(sources); !s) {
      observations = s.error();
    } else {
      calib::JigCaptureOptions options;
      options.profiles = board->cameras;  // the checkerboard's exposure during, the sensing one after
      observations = calib::capture_checkerboard(sources, *jig, options, terminal_progress());
    }
    for (CameraSource* c : sources) c->stop();
  } else {
    fmt::print(stderr, "calibrate cameras: give --board (its jig) or --images DIR with --squares and --square-mm\n");
    return kExitUsage;
  }
  if (print_if_failed(observations)) return kExitFailure;
  const double capture_s = seconds_since(start);
  const auto solve_start = std::chrono::steady_clock::now();
  auto calibration = calib::calibrate_cameras(*observations, spec, {});
  if (print_if_failed(calibration)) return kExitFailure;
  const double solve_s = seconds_since(solve_start);
  if (auto s = calib::write_camera_files(*calibration, o.out); print_if_failed(s)) return kExitFailure;
  nlohmann::json report = calib::camera_report(*calibration);
  report["checkerboard"] = {{"squares", {spec.squares_x, spec.squares_y}}, {"square_mm", spec.square_mm}, {"pattern", to_string(spec.pattern)}};
  if (spec.charuco()) {
    report["checkerboard"]["marker_mm"] = spec.marker_mm;
    report["checkerboard"]["dictionary"] = spec.dictionary;
  }
  report["timings_s"] = {{"capture", capture_s}, {"camera_calibration", solve_s}};
  if (live_report.contains("live")) report["live"] = live_report["live"];
  if (auto s = write_file_atomically(std::filesystem::path(o.out) / "report.json", report.dump(2) + "\n"); print_if_failed(s)) return kExitFailure;
  for (const auto& c : calibration->cameras) {
    const auto& k = c.model.intrinsics();
    fmt::print("{}: RMS {:.3f} px (joint {:.3f} px), f = ({:.2f}, {:.2f}) px, c = ({:.2f}, {:.2f}) px\n", c.name,
               c.rms_px, c.joint_rms_px, k.fx, k.fy, k.cx, k.cy);
  }
  for (const auto& f : calibration->failures) fmt::print(stderr, "failed: {}\n", f);
  fmt::print("{}: cameras.json, camera_*.yml and report.json ({})\n", o.out, calibration->ok() ? "ok" : "FAILED");
  return calibration->ok() ? kExitOk : kExitFailure;
}

nlohmann::json read_json_or_empty(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json::object();
  }
}

std::vector<std::string> failures_of_other_stages(const nlohmann::json& report, std::initializer_list<std::string_view> stage) {
  std::vector<std::string> kept;
  for (const auto& f : report.value("failures", std::vector<std::string>{})) {
    if (std::none_of(stage.begin(), stage.end(), [&](std::string_view p) { return f.starts_with(p); })) kept.push_back(f);
  }
  return kept;
}

// Stage II on a folder with stage I's files: the projector, the lookup table, the gates.
int calibrate_lut(const std::string& board_path, const std::string& dir_name) {
  const std::filesystem::path dir(dir_name);
  auto board = load_board(board_path);
  if (print_if_failed(board)) return kExitFailure;
  if (board->projectors.empty()) {
    fmt::print(stderr, "{}: the board has no projector\n", board_path);
    return kExitFailure;
  }
  calib::Stage2Options options;
  options.board_id = board->name;
  options.projector_name = board->projectors[0].name;
  options.projector = board->projectors[0].resolution;
  options.progress = terminal_progress();
  auto stage2 = calib::run_stage2(dir, options);
  nlohmann::json report = read_json_or_empty(dir / "report.json");
  std::vector<std::string> failures = failures_of_other_stages(report, {"projector", "lut"});
  if (!stage2) {
    // Named for this stage, so that running it again replaces it.
    const std::string& m = stage2.error().message;
    failures.push_back(m.starts_with("projector") || m.starts_with("lut") ? m : "lut: " + m);
  } else {
    const nlohmann::json keys = stage2->report();
    report["projector"] = keys["projector"];
    report["lut"] = keys["lut"];
    report["timings_s"]["projector_calibration"] = stage2->projector_s;
    report["timings_s"]["lut_build"] = stage2->lut_build_s;
    failures.insert(failures.end(), stage2->failures.begin(), stage2->failures.end());
    const auto& k = stage2->projector.model.intrinsics();
    fmt::print("projector: RMS {:.3f} px over {} of {} points, f = ({:.1f}, {:.1f}) px, c = ({:.1f}, {:.1f}) px\n",
               stage2->projector.rms_px, stage2->projector.points_used, stage2->projector.points, k.fx, k.fy, k.cx, k.cy);
    fmt::print("lut: {:.1f} MB in {:.2f} s, holes {:.2f} % of the covered projector area\n", stage2->lut_bytes / 1e6,
               stage2->lut_build_s, 100 * stage2->hole_fraction);
  }
  report["failures"] = failures;
  report["ok"] = failures.empty();
  if (auto s = write_file_atomically(dir / "report.json", report.dump(2) + "\n"); print_if_failed(s)) return kExitFailure;
  for (const auto& f : failures) fmt::print(stderr, "failed: {}\n", f);
  fmt::print("{}: calibration.json, projector_*.yml, lut.bin, pictures/ and report.json ({})\n", dir_name,
             failures.empty() ? "ok" : "FAILED");
  return failures.empty() ? kExitOk : kExitFailure;
}

namespace {

// The one command: cameras (unless a folder of calibrated cameras is given), the scan, the
// projector and the lookup table, stopping at the first stage that fails its gates.
int calibrate_all(const std::string& board_path, const std::string& out, const std::string& cameras_dir, const std::string& shell,
                  const std::string& save_capture, bool live_cameras, const std::string& live_view) {
  const auto start = std::chrono::steady_clock::now();
  auto step = [&](int n, const std::string& what) {
    fmt::print(stderr, "[{:5.1f} s] step {}/3: {}\n", seconds_since(start), n, what);
  };
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    fmt::print(stderr, "{}: cannot create the folder: {}\n", out, ec.message());
    return kExitFailure;
  }
  if (cameras_dir.empty()) {
    step(1, live_cameras ? "camera calibration, live: hold the checkerboard in front of the cameras and move it"
                         : "camera calibration on the jig");
    CameraOptions o;
    o.board = board_path;
    o.out = out;
    o.live = live_cameras;
    o.live_view = live_view;
    o.shell_back_s = 30;  // the scan follows: time to put the shell back after a hand-held board
    if (int rc = calibrate_cameras(o); rc != kExitOk) return rc;
  } else {
    step(1, "cameras from " + cameras_dir);
    const std::filesystem::path from(cameras_dir);
    if (!std::filesystem::exists(from / "cameras.json")) {
      fmt::print(stderr, "{}: no cameras.json (run 'touchshell calibrate cameras --out {}' first)\n", cameras_dir, cameras_dir);
      return kExitFailure;
    }
    if (std::filesystem::absolute(from) != std::filesystem::absolute(out)) {
      for (const auto& entry : std::filesystem::directory_iterator(from)) {
        const std::string name = entry.path().filename().string();
        if (name == "cameras.json" || name == "report.json" || (name.starts_with("camera_") && name.ends_with(".yml"))) {
          std::filesystem::copy_file(entry.path(), std::filesystem::path(out) / name,
                                     std::filesystem::copy_options::overwrite_existing, ec);
          if (ec) {
            fmt::print(stderr, "{}: cannot copy into {}: {}\n", entry.path().string(), out, ec.message());
            return kExitFailure;
          }
        }
      }
    }
  }
  step(2, "structured-light scan");
  ScanOptions scan;
  scan.board = board_path;
  scan.dir = out;
  scan.shell = shell;
  scan.save_capture = save_capture;
  if (int rc = calibrate_scan(scan); rc != kExitOk) return rc;
  step(3, "projector calibration and lookup table");
  const int rc = calibrate_lut(board_path, out);
  fmt::print(stderr, "[{:5.1f} s] calibration {}\n", seconds_since(start), rc == kExitOk ? "done" : "FAILED");
  return rc;
}
}  // namespace

void add_calibrate_commands(CLI::App& app, int& result) {
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Calibrate the box: with --board and --out, everything in one go (cameras, scan, projector, "
                   "lookup table); or one stage with a subcommand");
  calibrate->require_subcommand(0, 1);
  auto all_board = std::make_shared<std::string>();
  auto all_out = std::make_shared<std::string>();
  auto all_cameras = std::make_shared<std::string>();
  auto all_shell = std::make_shared<std::string>();
  auto all_save = std::make_shared<std::string>();
  auto all_live = std::make_shared<bool>(false);
  auto all_live_view = std::make_shared<std::string>();
  calibrate->add_option("--board", *all_board, "the board");
  calibrate->add_option("--shell", *all_shell, "the shell to calibrate, by its name in the board's shells (default: the first)");
  calibrate->add_option("--out", *all_out,
                        "folder for everything: report.json, lut.bin, surface.ply, calibration.json, pictures/, ...");
  calibrate->add_option("--cameras", *all_cameras, "a folder with calibrated cameras (cameras.json) to use instead of "
                                                    "calibrating them on the jig");
  calibrate->add_option("--save-capture", *all_save, "also write every frame the scan used into this folder (PNG per camera "
                                                     "and pattern, index.json); 'calibrate scan --from-capture' decodes it again");
  calibrate->add_flag("--live-cameras", *all_live, "calibrate the cameras live: someone holds a checkerboard in front of them "
                                                    "and moves it (as 'calibrate cameras --live')");
  calibrate->add_option("--live-view", *all_live_view, "with --live-cameras: write the live view here after every frame set");
  calibrate->callback([calibrate, all_board, all_out, all_cameras, all_shell, all_save, all_live, all_live_view, &result] {
    if (!calibrate->get_subcommands().empty()) return;
    if (all_board->empty() || all_out->empty()) {
      throw CLI::RequiredError("calibrate needs --board and --out (or a subcommand: cameras, scan, lut)");
    }
    if (*all_live && !all_cameras->empty()) throw CLI::ValidationError("--live-cameras", "calibrates the cameras: not with --cameras");
    result = calibrate_all(*all_board, *all_out, *all_cameras, *all_shell, *all_save, *all_live, *all_live_view);
  });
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
  cameras->add_option("--pattern", o->pattern, "with --squares: checkerboard (the default) or charuco (a ChArUco board)")
      ->check(CLI::IsMember({"checkerboard", "charuco"}));
  cameras->add_option("--marker-mm", o->marker_mm, "with --pattern charuco: the side of one marker in mm, as printed");
  cameras->add_option("--dictionary", o->dictionary,
                      fmt::format("with --pattern charuco: its markers' ArUco dictionary (default {})", kDefaultArucoDictionary));
  cameras->add_option("--out", o->out, "folder for cameras.json, camera_<name>.yml and report.json")->required();
  cameras->add_flag("--live", o->live,
                    "guided: hold the checkerboard in front of the cameras and move it; views are kept when it is "
                    "still and adds coverage, until every gate passes (pictures/live_view.png shows the coverage)");
  cameras->add_option("--live-view", o->live_view, "with --live: write the live view (corners, coverage) to this PNG or JPEG "
                                                   "after every frame set");
  cameras->add_option("--timeout-s", o->live_timeout_s, "with --live: give up after this long, saying which gates did not pass")
      ->check(CLI::Range(1.0, 86400.0));
  cameras->callback([o, &result] { result = calibrate_cameras(*o); });

  auto so = std::make_shared<ScanOptions>();
  CLI::App* scan = calibrate->add_subcommand(
      "scan", "Structured light: project the circle patterns, decode them in every camera, triangulate, and "
              "build the dense surface (needs cameras.json from 'calibrate cameras' in the same folder)");
  scan->add_option("--board", so->board, "the board whose devices scan (not needed with --from-capture)");
  scan->add_option("--calibration", so->dir, "the calibration folder: reads cameras.json, writes surface.ply, "
                                             "surface.obj, circles.json, pictures/ and report.json")->required();
  scan->add_option("--strategy", so->strategy,
                   "circles: binary-coded circles with inverse planes and a phase shift (51 images); gray: "
                   "Gray-code stripes decoded per pixel (46 images), for comparison")
      ->check(CLI::IsMember({"circles", "gray"}))
      ->capture_default_str();
  scan->add_option("--shell", so->shell, "the shell to scan, by its name in the board's shells (default: the first)");
  scan->add_option("--save-capture", so->save_capture, "also write every frame the scan used into this folder");
  auto* from = scan->add_option("--from-capture", so->from_capture,
                                "decode a folder that --save-capture wrote instead of capturing (no devices are opened)");
  auto* opencv = scan->add_option("--from-opencv", so->opencv_capture,
                                  "decode a capture in OpenCV's GrayCodePattern layout: DIR/<camera>/ with the pattern "
                                  "images in OpenCV's order, then white, then black (sorted by file name)");
  scan->add_option("--projector-size", so->projector_size, "with --from-opencv and no --board: the projector's W,H")
      ->expected(2)
      ->delimiter(',');
  from->excludes(opencv);
  scan->callback([so, &result] { result = calibrate_scan(*so); });

  auto lut_board = std::make_shared<std::string>();
  auto lut_dir = std::make_shared<std::string>();
  CLI::App* lut = calibrate->add_subcommand(
      "lut", "Projector calibration from the scan's correspondences, then the lookup table (needs cameras.json, "
             "circles.json and surface.ply in the folder)");
  lut->add_option("--board", *lut_board, "the board")->required();
  lut->add_option("--calibration", *lut_dir, "the calibration folder: writes calibration.json, projector_<name>.yml, "
                                             "lut.bin, pictures/ and report.json")->required();
  lut->callback([lut_board, lut_dir, &result] { result = calibrate_lut(*lut_board, *lut_dir); });

  add_eval_calibration_command(app, result);
}

}  // namespace touchshell::cli
