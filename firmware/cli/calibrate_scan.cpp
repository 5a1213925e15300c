// touchshell calibrate scan: the structured-light scan on the board's devices, or decoded
// again from a saved capture (no devices), then triangulated into the surface.
#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>

#include "board_devices.h"
#include "calibrate_stages.h"
#include "commands.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/capture_files.h"
#include "touchshell/calib/gray_code.h"
#include "touchshell/calib/scan.h"
#include "touchshell/calib/scan_capture.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/board.h"
#include "touchshell/core/mesh_io.h"

namespace touchshell::cli {
namespace {

// The frames the scan decodes, and where they came from.
struct ScanInput {
  calib::SavedScanCapture saved;
  nlohmann::json source;  // for the report
};

// Captures on the board's devices: patterns through its projector, filters over its GPIO
// lines, frames from its cameras.
Result<ScanInput> capture_on_devices(const ScanOptions& o, const std::vector<calib::Pattern>& patterns, const Board& board) {
  SteppedClock clock;  // a sim board's; real devices keep their own steady clock
  auto devices = open_board_devices(board, clock, ProjectorUse::patterns);
  if (!devices) return devices.error();
  DeviceSet& set = *devices->devices;
  const std::vector<CameraSource*> sources = set.camera_sources();
  if (auto s = start_cameras(sources); !s) return s.error();
  calib::ScanCaptureOptions options;
  options.profiles = board.cameras;  // the scan's exposure during, the sensing one after
  auto capture = calib::capture_patterns(sources, set.projector(), set.gpio_lines(), patterns, options, terminal_progress());
  for (CameraSource* c : sources) c->stop();
  if (!capture) return capture.error();
  ScanInput in;
  in.saved.strategy = o.strategy;
  in.saved.projector_name = set.projector().name();
  in.saved.projector = set.projector().size();
  for (CameraSource* c : sources) in.saved.cameras.push_back(c->name());
  in.saved.capture = std::move(*capture);
  in.source = {{"from", "devices"}};
  if (!o.save_capture.empty()) {
    if (auto s = calib::write_scan_capture(o.save_capture, in.saved, patterns); !s) return s.error();
    fmt::print(stderr, "scan: every frame the scan used is in {} (index.json)\n", o.save_capture);
    in.source["saved_to"] = o.save_capture;
  }
  return in;
}

Result<ImageSize> projector_size_for(const ScanOptions& o, const std::optional<Board>& board) {
  if (o.projector_size.size() == 2) return ImageSize{o.projector_size[0], o.projector_size[1]};
  if (board) return board->projectors.front().resolution;
  return make_error("calibrate scan: --from-opencv needs the projector's size: --projector-size W,H or --board");
}

}  // namespace

int calibrate_scan(const ScanOptions& o) {
  const std::filesystem::path dir(o.dir);
  const bool from_files = !o.from_capture.empty() || !o.opencv_capture.empty();
  std::optional<Board> board;
  if (!o.board.empty()) {
    auto loaded = load_board(o.board);
    if (loaded) loaded = board_with_shell(*loaded, o.shell.empty() ? loaded->shells.front().name : o.shell);
    if (print_if_failed(loaded)) return kExitFailure;
    board = std::move(*loaded);
  } else if (!from_files) {
    fmt::print(stderr, "calibrate scan: --board is needed to scan on the devices (or --from-capture DIR)\n");
    return kExitUsage;
  }
  auto cameras = calib::read_cameras_json(dir / "cameras.json");
  if (!cameras) {
    fmt::print(stderr, "{} (run 'touchshell calibrate cameras --out {}' first)\n", cameras.error().message, o.dir);
    return kExitFailure;
  }

  // The capture's own strategy and projector decide the patterns when it comes from files.
  const auto start_capture = std::chrono::steady_clock::now();
  Result<ScanInput> input = make_error("no input");
  if (!o.from_capture.empty()) {
    auto saved = calib::read_scan_capture(o.from_capture);
    if (saved) input = ScanInput{std::move(*saved), {{"from", "capture"}, {"folder", o.from_capture}}};
    else input = saved.error();
  } else if (!o.opencv_capture.empty()) {
    auto size = projector_size_for(o, board);
    auto saved = size ? calib::read_opencv_gray_code_capture(o.opencv_capture, *size) : Result<calib::SavedScanCapture>(size.error());
    if (saved) {
      if (board) saved->projector_name = board->projectors.front().name;
      input = ScanInput{std::move(*saved), {{"from", "opencv_gray_code"}, {"folder", o.opencv_capture}}};
    } else {
      input = saved.error();
    }
  }
  if (from_files && !input) {
    fmt::print(stderr, "{}\n", input.error().message);
    return kExitFailure;
  }
  const std::string strategy = input ? input->saved.strategy : o.strategy;
  const ImageSize projector = input ? input->saved.projector : board->projectors.front().resolution;
  const bool gray = strategy == "gray";
  const calib::GrayCodeOptions gray_options;
  calib::CirclePatternOptions pattern_options;
  pattern_options.projector = projector;
  if (gray) pattern_options = calib::gray_code_grid(projector, gray_options);
  const calib::CircleGrid grid(pattern_options);
  const auto patterns = gray ? calib::gray_code_patterns(projector) : grid.patterns();
  if (!from_files) input = capture_on_devices(o, patterns, *board);
  if (print_if_failed(input)) return kExitFailure;
  const calib::ScanCapture& capture = input->saved.capture;
  const std::vector<std::string>& names = input->saved.cameras;
  if (cameras->size() != names.size()) {
    fmt::print(stderr, "{}: {} cameras calibrated, but the scan has {}\n", o.dir, cameras->size(), names.size());
    return kExitFailure;
  }
  if (board && board->projectors.front().resolution != projector) {
    const ImageSize b = board->projectors.front().resolution;
    fmt::print(stderr, "the capture was made with a {}x{} projector, but the board's is {}x{}\n", projector.width, projector.height,
               b.width, b.height);
    return kExitFailure;
  }
  const double capture_s = seconds_since(start_capture);
  auto start = std::chrono::steady_clock::now();
  std::vector<calib::CameraDecoding> decodings;
  for (size_t c = 0; c < names.size(); ++c) {
    std::map<std::string, cv::Mat> images;
    for (const auto& [name, per_camera] : capture.images) images[name] = per_camera[c];
    if (gray) {
      auto decoded = calib::decode_gray_code(projector, images, gray_options);
      if (print_if_failed(decoded)) return kExitFailure;
      decodings.push_back(calib::gray_code_correspondences(grid, *decoded, gray_options));
    } else {
      auto decoded = calib::decode_circles(grid, images, {});
      if (print_if_failed(decoded)) return kExitFailure;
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
    for (size_t c = 0; c < names.size(); ++c) {
      cv::imwrite((dir / "pictures" / fmt::format("decoded_{}.png", names[c])).string(),
                  calib::decoded_circles_picture(capture.images.at(gray ? "white" : "shift0_full")[c], decodings[c],
                                                 scan->surface.reliable_ids));
    }
    cv::imwrite((dir / "pictures" / "surface.png").string(), calib::surface_picture(scan->surface.mesh, cameras->front()));
    // Quality gates of the scan.
    if (scan->circles_reliable < 200) {
      failures.push_back(fmt::format("scan: only {} reliable circles (at least 200 are needed)", scan->circles_reliable));
    }
    if (scan->triangulation_rms_px > 0.5) {
      failures.push_back(fmt::format("scan: triangulation RMS {:.2f} px is over 0.5 px", scan->triangulation_rms_px));
    }
    report["scan"] = {{"strategy", strategy},
                      {"capture", input->source},
                      {"circles_projected", scan->circles_projected},
                      {"circles_detected", scan->circles_detected},
                      {"circles_triangulated", scan->circles_triangulated},
                      {"circles_reliable", scan->circles_reliable},
                      {"triangulation_rms_px", scan->triangulation_rms_px},
                      {"display_latency_frames", capture.latency_frames},
                      {"images", patterns.size()},
                      {"surface_vertices", scan->surface.mesh.positions.size()}};
  }
  report["failures"] = failures;
  report["ok"] = failures.empty();
  report["timings_s"]["scan_capture"] = capture_s;
  report["timings_s"]["decode"] = decode_s;
  report["timings_s"]["triangulation_and_surface"] = surface_s;
  if (auto s = write_file_atomically(dir / "report.json", report.dump(2) + "\n"); print_if_failed(s)) return kExitFailure;
  if (scan) {
    fmt::print("scan: {} circles projected, detected per camera {}, {} reliable, triangulation RMS {:.3f} px\n",
               scan->circles_projected, nlohmann::json(scan->circles_detected).dump(), scan->circles_reliable,
               scan->triangulation_rms_px);
  }
  for (const auto& f : failures) fmt::print(stderr, "failed: {}\n", f);
  fmt::print("{}: surface.ply, surface.obj, circles.json, pictures/ and report.json ({})\n", o.dir,
             failures.empty() ? "ok" : "FAILED");
  return failures.empty() ? kExitOk : kExitFailure;
}

}  // namespace touchshell::cli
