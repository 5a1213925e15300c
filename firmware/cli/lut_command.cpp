// touchshell lut info|export, touchshell export: the lookup table and the calibration for
// other tools and engines.
#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "touchshell/calib/calibration_stage2.h"
#include "touchshell/calib/exports.h"
#include "touchshell/calib/lut_builder.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/core/atomic_file.h"
#include "touchshell/core/mesh_io.h"

namespace touchshell::cli {
namespace {

// The camera names, from calibration.json beside the table when there is one.
std::vector<std::string> camera_names(const std::filesystem::path& lut_file, int count) {
  std::vector<std::string> names;
  if (auto cameras = calib::read_cameras_json(lut_file.parent_path() / "calibration.json")) {
    for (const auto& c : *cameras) names.push_back(c.name);
  }
  if (static_cast<int>(names.size()) != count) {
    names.clear();
    for (int c = 0; c < count; ++c) names.push_back(fmt::format("cam{}", c));
  }
  return names;
}

int lut_info(const std::string& file) {
  auto lut = LookupTable::load(file);
  if (print_if_failed(lut)) return kExitFailure;
  const ImageSize p = lut->projector_size();
  fmt::print("{}: board \"{}\", calibration \"{}\", {:.1f} MB\n", file, lut->board_id(), lut->calibration_id(),
             lut->bytes().size() / 1e6);
  fmt::print("projector {}x{}: {} pixels with a surface point ({:.1f} %)\n", p.width, p.height, lut->projector_entries(),
             100.0 * lut->projector_entries() / (static_cast<double>(p.width) * p.height));
  for (int c = 0; c < lut->camera_count(); ++c) {
    const ImageSize s = lut->camera_size(c);
    fmt::print("camera {} {}x{}: {} pixels ({:.1f} %)\n", c, s.width, s.height, lut->camera_entries(c),
               100.0 * lut->camera_entries(c) / (static_cast<double>(s.width) * s.height));
  }
  return kExitOk;
}

int lut_export(const std::string& file, const std::string& out, int step) {
  auto lut = LookupTable::load(file);
  if (print_if_failed(lut)) return kExitFailure;
  std::ostringstream csv;
  if (auto s = calib::write_lut_csv(*lut, camera_names(file, lut->camera_count()), step, csv); print_if_failed(s)) return kExitFailure;
  if (auto s = write_file_atomically(out, csv.str()); print_if_failed(s)) return kExitFailure;
  fmt::print("{}: {:.1f} MB of CSV\n", out, csv.str().size() / 1e6);
  return kExitOk;
}

int export_calibration(const std::string& dir_name, const std::string& out_name, double near_mm, double far_mm) {
  const std::filesystem::path dir(dir_name), out(out_name);
  auto cameras = calib::read_cameras_json(dir / "calibration.json");
  auto projector = calib::read_projector(dir / "calibration.json");
  if (!cameras || !projector) {
    fmt::print(stderr, "{} (run 'touchshell calibrate --board B --out {}' first)\n",
               !cameras ? cameras.error().message : projector.error().message, dir_name);
    return kExitFailure;
  }
  auto surface = read_mesh(dir / "surface.ply");
  if (print_if_failed(surface)) return kExitFailure;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    fmt::print(stderr, "{}: cannot create the folder: {}\n", out_name, ec.message());
    return kExitFailure;
  }
  std::vector<calib::LutView> views;
  for (const auto& c : *cameras) views.push_back({c.name, c.model, c.camera_from_gfx3});
  const nlohmann::json engines =
      calib::engine_calibration(views, {projector->name, projector->model, projector->projector_from_gfx3}, near_mm, far_mm);
  if (auto s = write_file_atomically(out / "engines.json", engines.dump(2) + "\n"); print_if_failed(s)) return kExitFailure;
  if (auto s = calib::write_surface_glb(*surface, out / "surface.glb"); print_if_failed(s)) return kExitFailure;
  if (auto s = write_mesh(*surface, out / "surface.obj", MeshFormat::obj); print_if_failed(s)) return kExitFailure;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.ends_with(".yml") || name == "calibration.json") {
      std::filesystem::copy_file(entry.path(), out / name, std::filesystem::copy_options::overwrite_existing, ec);
      if (ec) {
        fmt::print(stderr, "{}: cannot copy: {}\n", entry.path().string(), ec.message());
        return kExitFailure;
      }
    }
  }
  fmt::print("{}: engines.json, calibration.json, OpenCV YAML per device, surface.glb and surface.obj\n", out_name);
  return kExitOk;
}

}  // namespace

void add_lut_commands(CLI::App& app, int& result) {
  CLI::App* lut = app.add_subcommand("lut", "Inspect and export a lookup table (lut.bin)");
  lut->require_subcommand(1);
  auto file = std::make_shared<std::string>();
  CLI::App* info = lut->add_subcommand("info", "Check a lookup table and print what it covers");
  info->add_option("--lut", *file, "the lut.bin file")->required();
  info->callback([file, &result] { result = lut_info(*file); });

  auto export_file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto format = std::make_shared<std::string>("csv");
  auto step = std::make_shared<int>(1);
  CLI::App* exp = lut->add_subcommand("export", "Export the table: one row per projector pixel with a surface point, "
                                                "a camera's cells empty where it does not see the point");
  exp->add_option("--lut", *export_file, "the lut.bin file")->required();
  exp->add_option("--format", *format, "csv")->check(CLI::IsMember({"csv"}))->capture_default_str();
  exp->add_option("--step", *step, "keep every N-th projector pixel each way")->check(CLI::Range(1, 1000))->capture_default_str();
  exp->add_option("--out", *out, "the file to write")->required();
  exp->callback([export_file, out, format, step, &result] {
    (void)format;  // csv is the one format; the option must outlive the parse
    result = lut_export(*export_file, *out, *step);
  });

  auto dir = std::make_shared<std::string>();
  auto export_out = std::make_shared<std::string>();
  auto near_mm = std::make_shared<double>(50);
  auto far_mm = std::make_shared<double>(2000);
  CLI::App* calibration = app.add_subcommand(
      "export", "Export a calibration for other engines: intrinsics and extrinsics as JSON (OpenCV, OpenGL, Unity, "
                "Unreal) and OpenCV YAML, the dense surface as glTF and OBJ (docs/exports.md)");
  calibration->add_option("--calibration", *dir, "the calibration folder (calibration.json, surface.ply)")->required();
  calibration->add_option("--near-mm", *near_mm, "the OpenGL near plane")->capture_default_str();
  calibration->add_option("--far-mm", *far_mm, "the OpenGL far plane")->capture_default_str();
  calibration->add_option("--out", *export_out, "the folder to write into")->required();
  calibration->callback([dir, export_out, near_mm, far_mm, &result] {
    result = export_calibration(*dir, *export_out, *near_mm, *far_mm);
  });
}

}  // namespace touchshell::cli
