// touchshell calibrate cameras, touchshell eval calibration
#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "touchshell/calib/camera_capture.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/calib/gray_code.h"
#include "touchshell/calib/scan.h"
#include "touchshell/calib/scan_capture.h"
#include "touchshell/core/mesh_io.h"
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

// A sim board's rig with its cameras started, as the capture stages need it.
Result<std::unique_ptr<sim::Rig>> started_sim_rig(const Board& board, Clock& clock) {
  auto rig = sim::Rig::create(board, clock);
  if (!rig) return rig.error();
  if (auto s = start_cameras((*rig)->camera_sources()); !s) return s.error();
  return rig;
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
    auto rig = started_sim_rig(*board, clock);
    if (!rig) {
      fmt::print(stderr, "{}\n", rig.error().message);
      return kExitFailure;
    }
    observations = calib::capture_checkerboard((*rig)->camera_sources(), (*rig)->checkerboard_jig(), {}, terminal_progress());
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

nlohmann::json read_json_or_empty(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json::object();
  }
}

// A stage run again replaces its own failures (they start with its names) and keeps the
// others' in the report.
std::vector<std::string> failures_of_other_stages(const nlohmann::json& report, std::initializer_list<std::string_view> stage) {
  std::vector<std::string> kept;
  for (const auto& f : report.value("failures", std::vector<std::string>{})) {
    if (std::none_of(stage.begin(), stage.end(), [&](std::string_view p) { return f.starts_with(p); })) kept.push_back(f);
  }
  return kept;
}

// `shell`: the board's shell profile to scan (its rig shell on a sim board); empty: the board's.
int calibrate_scan(const std::string& board_path, const std::string& dir_name, const std::string& strategy, const std::string& shell) {
  const std::filesystem::path dir(dir_name);
  auto board = load_board(board_path);
  if (board) board = board_with_shell(*board, shell.empty() ? board->shells.front().name : shell);
  if (!board) {
    fmt::print(stderr, "{}\n", board.error().message);
    return kExitFailure;
  }
  if (!board->sim) {
    fmt::print(stderr, "calibrate scan: live scanning needs a sim board here (the real camera and projector "
                       "backends are not built yet)\n");
    return kExitUsage;
  }
  auto cameras = calib::read_cameras_json(dir / "cameras.json");
  if (!cameras) {
    fmt::print(stderr, "{} (run 'touchshell calibrate cameras --out {}' first)\n", cameras.error().message, dir_name);
    return kExitFailure;
  }
  SteppedClock clock;
  auto rig = started_sim_rig(*board, clock);
  if (!rig) {
    fmt::print(stderr, "{}\n", rig.error().message);
    return kExitFailure;
  }
  const std::vector<CameraSource*> sources = (*rig)->camera_sources();
  if (cameras->size() != sources.size()) {
    fmt::print(stderr, "{}: {} cameras calibrated, but the board has {}\n", dir_name, cameras->size(), sources.size());
    return kExitFailure;
  }
  const bool gray = strategy == "gray";
  const calib::GrayCodeOptions gray_options;
  calib::CirclePatternOptions pattern_options;
  pattern_options.projector = (*rig)->projector().size();
  if (gray) pattern_options = calib::gray_code_grid((*rig)->projector().size(), gray_options);
  const calib::CircleGrid grid(pattern_options);
  const auto patterns = gray ? calib::gray_code_patterns((*rig)->projector().size()) : grid.patterns();

  auto start = std::chrono::steady_clock::now();
  auto capture = calib::capture_patterns(sources, (*rig)->projector(), (*rig)->gpio_lines(), patterns, {},
                                         terminal_progress());
  if (!capture) {
    fmt::print(stderr, "{}\n", capture.error().message);
    return kExitFailure;
  }
  const double capture_s = seconds_since(start);
  start = std::chrono::steady_clock::now();
  std::vector<calib::CameraDecoding> decodings;
  for (size_t c = 0; c < sources.size(); ++c) {
    std::map<std::string, cv::Mat> images;
    for (const auto& [name, per_camera] : capture->images) images[name] = per_camera[c];
    if (gray) {
      auto decoded = calib::decode_gray_code((*rig)->projector().size(), images, gray_options);
      if (!decoded) {
        fmt::print(stderr, "{}\n", decoded.error().message);
        return kExitFailure;
      }
      decodings.push_back(calib::gray_code_correspondences(grid, *decoded, gray_options));
    } else {
      auto decoded = calib::decode_circles(grid, images, {});
      if (!decoded) {
        fmt::print(stderr, "{}\n", decoded.error().message);
        return kExitFailure;
      }
      decodings.push_back(std::move(*decoded));
    }
  }
  const double decode_s = seconds_since(start);
  start = std::chrono::steady_clock::now();
  auto scan = calib::reconstruct_surface(grid, decodings, *cameras, {}, {});
  const double surface_s = seconds_since(start);
  nlohmann::json report = read_json_or_empty(dir / "report.json");
  std::vector<std::string> failures = failures_of_other_stages(report, {"scan", "surface"});
  if (!scan) {
    failures.push_back(scan.error().message);
  } else {
    if (auto s = write_mesh(scan->surface.mesh, dir / "surface.ply", MeshFormat::ply_binary); !s) failures.push_back(s.error().message);
    if (auto s = write_mesh(scan->surface.mesh, dir / "surface.obj", MeshFormat::obj); !s) failures.push_back(s.error().message);
    nlohmann::json circles = nlohmann::json::array();
    for (const auto& [id, p] : scan->points) {
      const auto* c = grid.circle(id);
      circles.push_back({{"id", id}, {"pro2", {c->centre.x, c->centre.y}}, {"gfx3_mm", {p.x(), p.y(), p.z()}}});
    }
    nlohmann::json shifts = nlohmann::json::array();
    for (const auto& sh : grid.options().shifts) shifts.push_back({sh.x, sh.y});
    const cv::Point2d origin = grid.circles().front().centre;
    const nlohmann::json grid_json = {{"pitch_px", grid.options().pitch_px}, {"radius_px", grid.options().radius_px},
                                      {"origin_px", {origin.x, origin.y}}, {"shifts", shifts}};
    if (auto s = write_file_atomically(dir / "circles.json",
                                       nlohmann::json{{"format", 1}, {"strategy", strategy}, {"grid", grid_json}, {"circles", circles}}.dump() + "\n");
        !s) {
      failures.push_back(s.error().message);
    }
    std::filesystem::create_directories(dir / "pictures");
    for (size_t c = 0; c < sources.size(); ++c) {
      cv::imwrite((dir / "pictures" / fmt::format("decoded_{}.png", sources[c]->name())).string(),
                  calib::decoded_circles_picture(capture->images.at(gray ? "white" : "shift0_full")[c], decodings[c],
                                                 scan->surface.reliable_ids));
    }
    cv::imwrite((dir / "pictures" / "surface.png").string(), calib::surface_picture(scan->surface.mesh, cameras->front()));
    // Quality gates of the scan.
    const int seen_twice_or_more = scan->circles_triangulated;
    if (scan->circles_reliable < 200) {
      failures.push_back(fmt::format("scan: only {} reliable circles (at least 200 are needed)", scan->circles_reliable));
    }
    if (scan->triangulation_rms_px > 0.5) {
      failures.push_back(fmt::format("scan: triangulation RMS {:.2f} px is over 0.5 px", scan->triangulation_rms_px));
    }
    report["scan"] = {{"strategy", strategy},
                      {"circles_projected", scan->circles_projected},
                      {"circles_detected", scan->circles_detected},
                      {"circles_triangulated", seen_twice_or_more},
                      {"circles_reliable", scan->circles_reliable},
                      {"triangulation_rms_px", scan->triangulation_rms_px},
                      {"display_latency_frames", capture->latency_frames},
                      {"images", patterns.size()},
                      {"surface_vertices", scan->surface.mesh.positions.size()}};
  }
  report["failures"] = failures;
  report["ok"] = failures.empty();
  report["timings_s"]["scan_capture"] = capture_s;
  report["timings_s"]["decode"] = decode_s;
  report["timings_s"]["triangulation_and_surface"] = surface_s;
  if (auto s = write_file_atomically(dir / "report.json", report.dump(2) + "\n"); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitFailure;
  }
  if (scan) {
    fmt::print("scan: {} circles projected, detected per camera {}, {} reliable, triangulation RMS {:.3f} px\n",
               scan->circles_projected, nlohmann::json(scan->circles_detected).dump(), scan->circles_reliable,
               scan->triangulation_rms_px);
  }
  for (const auto& f : failures) fmt::print(stderr, "failed: {}\n", f);
  fmt::print("{}: surface.ply, surface.obj, circles.json, pictures/ and report.json ({})\n", dir_name,
             failures.empty() ? "ok" : "FAILED");
  return failures.empty() ? kExitOk : kExitFailure;
}

// Stage II on a folder with stage I's files: the projector, the lookup table, the gates.
int calibrate_lut(const std::string& board_path, const std::string& dir_name) {
  const std::filesystem::path dir(dir_name);
  auto board = load_board(board_path);
  if (!board) {
    fmt::print(stderr, "{}\n", board.error().message);
    return kExitFailure;
  }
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
  if (auto s = write_file_atomically(dir / "report.json", report.dump(2) + "\n"); !s) {
    fmt::print(stderr, "{}\n", s.error().message);
    return kExitFailure;
  }
  for (const auto& f : failures) fmt::print(stderr, "failed: {}\n", f);
  fmt::print("{}: calibration.json, projector_*.yml, lut.bin, pictures/ and report.json ({})\n", dir_name,
             failures.empty() ? "ok" : "FAILED");
  return failures.empty() ? kExitOk : kExitFailure;
}

// The one command: cameras (unless a folder of calibrated cameras is given), the scan, the
// projector and the lookup table, stopping at the first stage that fails its gates.
int calibrate_all(const std::string& board_path, const std::string& out, const std::string& cameras_dir, const std::string& shell) {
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
    step(1, "camera calibration on the jig");
    CameraOptions o;
    o.board = board_path;
    o.out = out;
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
  if (int rc = calibrate_scan(board_path, out, "circles", shell); rc != kExitOk) return rc;
  step(3, "projector calibration and lookup table");
  const int rc = calibrate_lut(board_path, out);
  fmt::print(stderr, "[{:5.1f} s] calibration {}\n", seconds_since(start), rc == kExitOk ? "done" : "FAILED");
  return rc;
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
  // The scan, when there is one.
  const std::filesystem::path folder(dir);
  const nlohmann::json circles = read_json_or_empty(folder / "circles.json");
  if (circles.contains("circles") && std::filesystem::exists(folder / "surface.ply")) {
    auto surface = read_mesh(folder / "surface.ply");
    if (!surface) {
      fmt::print(stderr, "{}\n", surface.error().message);
      return kExitFailure;
    }
    calib::CirclePatternOptions pattern_options;
    pattern_options.projector = board->projectors[0].resolution;
    try {
      const auto& g = circles.at("grid");
      pattern_options.pitch_px = g.at("pitch_px").get<double>();
      pattern_options.radius_px = g.at("radius_px").get<double>();
      pattern_options.origin_px = cv::Point2d(g.at("origin_px").at(0).get<double>(), g.at("origin_px").at(1).get<double>());
      pattern_options.shifts.clear();
      for (const auto& sh : g.at("shifts")) pattern_options.shifts.emplace_back(sh.at(0).get<double>(), sh.at(1).get<double>());
    } catch (const nlohmann::json::exception& e) {
      fmt::print(stderr, "{}: not a valid circles.json: {}\n", (folder / "circles.json").string(), e.what());
      return kExitFailure;
    }
    const calib::CircleGrid grid(pattern_options);
    std::map<int, Eigen::Vector3d> points;
    for (const auto& c : circles["circles"]) {
      const auto& p = c.at("gfx3_mm");
      points[c.at("id").get<int>()] = {p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()};
    }
    const eval::ScanError scan = eval::scan_errors(grid, points, *surface, (*rig)->truth());
    doc["scan"] = {{"circles_on_shell_seen_by_2", scan.circles_on_shell_seen_by_2},
                   {"circles_reliable_of_those", scan.circles_reliable_of_those},
                   {"wrong_ids", scan.wrong_ids},
                   {"circles_centre_on_shell_seen_by_2", scan.centre_seen_by_2},
                   {"circles_reliable_of_centre_seen", scan.centre_seen_by_2_reliable}};
    doc["surface_mm"] = {{"mean", scan.surface_mean_mm}, {"p95", scan.surface_p95_mm}};
    fmt::print("scan: {} of {} circles on the shell seen whole by 2+ cameras reliably decoded ({:.1f} %; by the "
               "centre alone {} of {}, {:.1f} %), {} wrong IDs; surface to the true shell: mean {:.3f} mm, p95 {:.3f} mm\n",
               scan.circles_reliable_of_those, scan.circles_on_shell_seen_by_2,
               100.0 * scan.circles_reliable_of_those / std::max(1, scan.circles_on_shell_seen_by_2),
               scan.centre_seen_by_2_reliable, scan.centre_seen_by_2,
               100.0 * scan.centre_seen_by_2_reliable / std::max(1, scan.centre_seen_by_2), scan.wrong_ids,
               scan.surface_mean_mm, scan.surface_p95_mm);
  }
  // The projector and the lookup table, when stage II has run.
  if (std::filesystem::exists(folder / "calibration.json") && std::filesystem::exists(folder / "lut.bin")) {
    auto projector = calib::read_projector(folder / "calibration.json");
    if (!projector) {
      fmt::print(stderr, "{}\n", projector.error().message);
      return kExitFailure;
    }
    const eval::ProjectorError pe = eval::projector_errors(projector->model, projector->projector_from_gfx3, (*rig)->truth());
    doc["projector"] = {{"focal_error_pct", pe.focal_error_pct},
                        {"position_error_mm", pe.position_error_mm},
                        {"principal_point_error_px", pe.principal_point_error_px},
                        {"rotation_error_deg", pe.rotation_error_deg}};
    fmt::print("projector: focal {:.3f} %, position {:.2f} mm, principal point {:.2f} px, rotation {:.3f} deg\n",
               pe.focal_error_pct, pe.position_error_mm, pe.principal_point_error_px, pe.rotation_error_deg);
    auto lut = LookupTable::load(folder / "lut.bin", {board->name, static_cast<int>(board->cameras.size())});
    if (!lut) {
      fmt::print(stderr, "{}\n", lut.error().message);
      return kExitFailure;
    }
    const eval::LutError le = eval::lut_errors(*lut, (*rig)->truth());
    doc["lut"] = {{"cam_to_pro_px", {{"median", le.cam_to_pro_median_px}, {"p95", le.cam_to_pro_p95_px}, {"samples", le.cam_to_pro_samples}}},
                  {"pro_to_gfx_mm", {{"mean", le.pro_to_gfx_mean_mm}, {"p95", le.pro_to_gfx_p95_mm}, {"samples", le.pro_to_gfx_samples}}}};
    fmt::print("lut: camera to projector median {:.3f} px, p95 {:.3f} px ({} pixels); projector to surface mean {:.3f} mm, "
               "p95 {:.3f} mm\n",
               le.cam_to_pro_median_px, le.cam_to_pro_p95_px, le.cam_to_pro_samples, le.pro_to_gfx_mean_mm, le.pro_to_gfx_p95_mm);
  }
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
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Calibrate the box: with --board and --out, everything in one go (cameras, scan, projector, "
                   "lookup table); or one stage with a subcommand");
  calibrate->require_subcommand(0, 1);
  auto all_board = std::make_shared<std::string>();
  auto all_out = std::make_shared<std::string>();
  auto all_cameras = std::make_shared<std::string>();
  auto all_shell = std::make_shared<std::string>();
  calibrate->add_option("--board", *all_board, "the board");
  calibrate->add_option("--shell", *all_shell, "the shell to calibrate, by its name in the board's shells (default: the first)");
  calibrate->add_option("--out", *all_out,
                        "folder for everything: report.json, lut.bin, surface.ply, calibration.json, pictures/, ...");
  calibrate->add_option("--cameras", *all_cameras, "a folder with calibrated cameras (cameras.json) to use instead of "
                                                    "calibrating them on the jig");
  calibrate->callback([calibrate, all_board, all_out, all_cameras, all_shell, &result] {
    if (!calibrate->get_subcommands().empty()) return;
    if (all_board->empty() || all_out->empty()) {
      throw CLI::RequiredError("calibrate needs --board and --out (or a subcommand: cameras, scan, lut)");
    }
    result = calibrate_all(*all_board, *all_out, *all_cameras, *all_shell);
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
  cameras->add_option("--out", o->out, "folder for cameras.json, camera_<name>.yml and report.json")->required();
  cameras->callback([o, &result] { result = calibrate_cameras(*o); });

  auto scan_board = std::make_shared<std::string>();
  auto scan_dir = std::make_shared<std::string>();
  CLI::App* scan = calibrate->add_subcommand(
      "scan", "Structured light: project the circle patterns, decode them in every camera, triangulate, and "
              "build the dense surface (needs cameras.json from 'calibrate cameras' in the same folder)");
  scan->add_option("--board", *scan_board, "the board (a sim board scans its simulated shell)")->required();
  scan->add_option("--calibration", *scan_dir, "the calibration folder: reads cameras.json, writes surface.ply, "
                                               "surface.obj, circles.json, pictures/ and report.json")->required();
  auto strategy = std::make_shared<std::string>("circles");
  scan->add_option("--strategy", *strategy,
                   "circles: binary-coded circles with inverse planes and a phase shift (51 images); gray: "
                   "Gray-code stripes decoded per pixel (46 images), for comparison")
      ->check(CLI::IsMember({"circles", "gray"}))
      ->capture_default_str();
  auto scan_shell = std::make_shared<std::string>();
  scan->add_option("--shell", *scan_shell, "the shell to scan, by its name in the board's shells (default: the first)");
  scan->callback([scan_board, scan_dir, strategy, scan_shell, &result] { result = calibrate_scan(*scan_board, *scan_dir, *strategy, *scan_shell); });

  auto lut_board = std::make_shared<std::string>();
  auto lut_dir = std::make_shared<std::string>();
  CLI::App* lut = calibrate->add_subcommand(
      "lut", "Projector calibration from the scan's correspondences, then the lookup table (needs cameras.json, "
             "circles.json and surface.ply in the folder)");
  lut->add_option("--board", *lut_board, "the board")->required();
  lut->add_option("--calibration", *lut_dir, "the calibration folder: writes calibration.json, projector_<name>.yml, "
                                             "lut.bin, pictures/ and report.json")->required();
  lut->callback([lut_board, lut_dir, &result] { result = calibrate_lut(*lut_board, *lut_dir); });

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
