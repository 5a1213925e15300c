// touchshell eval calibration: a calibration folder against the simulator's truth. This is
// evaluation code, the only kind besides tests that may read the truth (DESIGN.md §3).
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "calibrate_stages.h"
#include "commands.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/calib/patterns.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/board.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/core/mesh_io.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {
namespace {

int eval_calibration(const std::string& board_path, const std::string& dir) {
  auto board = load_board(board_path);
  if (print_if_failed(board)) return kExitFailure;
  if (!board->sim) {
    fmt::print(stderr, "{}: eval calibration needs a sim board (it compares with the simulator's truth)\n", board_path);
    return kExitUsage;
  }
  auto cameras = calib::read_cameras_json(std::filesystem::path(dir) / "cameras.json");
  if (print_if_failed(cameras)) return kExitFailure;
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  if (print_if_failed(rig)) return kExitFailure;
  auto errors = eval::camera_errors(*cameras, (*rig)->truth());
  if (print_if_failed(errors)) return kExitFailure;
  nlohmann::json doc = {{"board", board->name}, {"cameras", nlohmann::json::array()}};
  // The scan, when there is one.
  const std::filesystem::path folder(dir);
  const nlohmann::json circles = read_json_or_empty(folder / "circles.json");
  if (circles.contains("circles") && std::filesystem::exists(folder / "surface.ply")) {
    auto surface = read_mesh(folder / "surface.ply");
    if (print_if_failed(surface)) return kExitFailure;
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
    if (print_if_failed(projector)) return kExitFailure;
    const eval::ProjectorError pe = eval::projector_errors(projector->model, projector->projector_from_gfx3, (*rig)->truth());
    doc["projector"] = {{"focal_error_pct", pe.focal_error_pct},
                        {"position_error_mm", pe.position_error_mm},
                        {"principal_point_error_px", pe.principal_point_error_px},
                        {"rotation_error_deg", pe.rotation_error_deg}};
    fmt::print("projector: focal {:.3f} %, position {:.2f} mm, principal point {:.2f} px, rotation {:.3f} deg\n",
               pe.focal_error_pct, pe.position_error_mm, pe.principal_point_error_px, pe.rotation_error_deg);
    auto lut = LookupTable::load(folder / "lut.bin", {board->name, static_cast<int>(board->cameras.size())});
    if (print_if_failed(lut)) return kExitFailure;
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
  if (auto s = write_file_atomically(std::filesystem::path(dir) / "truth.json", doc.dump(2) + "\n"); print_if_failed(s)) return kExitFailure;
  return kExitOk;
}

}  // namespace

void add_eval_calibration_command(CLI::App& app, int& result) {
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
