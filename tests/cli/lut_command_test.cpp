// touchshell lut info|export and touchshell export, on a small table built here.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "bowl_mesh.h"
#include "test_support.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/lut_builder.h"
#include "touchshell/core/mesh_io.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;

// A bowl 200 mm across at z = 300..340 mm, two cameras (the second sees only part of it) and
// a projector, written as a calibration folder: lut.bin, calibration.json, surface.ply.
struct SmallCalibration {
  testing::TempDir dir;
  TriangleMesh surface;
  calib::LutInput input;
  size_t projector_entries = 0;

  SmallCalibration() {
    surface = testing::bowl_mesh(40, 100, 340, 40, 50);
    input.cameras.push_back({"left", CameraModel({160, 120}, {150, 150, 79.5, 59.5}), Rigid3d()});
    input.cameras.push_back({"right", CameraModel({160, 120}, {300, 300, 79.5, 59.5}),
                             camera_from_world_look_at({60, 0, 0}, {90, 0, 300}, {0, -1, 0})});
    input.projector = {"proj0", CameraModel({320, 180}, {400, 400, 159.5, 89.5}),
                       camera_from_world_look_at({0, -20, -20}, {0, 0, 320}, {0, -1, 0})};
    input.surface = &surface;
    input.board_id = "small";
    input.calibration_id = "small-1";
    auto lut = calib::build_lookup_table(input, {});
    if (!lut || !lut->write(dir / "lut.bin")) throw std::runtime_error("cannot build the small table");
    projector_entries = lut->projector_entries();
    json cameras = json::array();
    for (const auto& c : input.cameras) {
      cameras.push_back({{"name", c.name}, {"model", calib::to_json(c.model)}, {"camera_from_gfx3", calib::to_json(c.from_gfx3)}});
    }
    const json calibration = {{"format", 1},
                              {"cameras", cameras},
                              {"projector",
                               {{"name", "proj0"},
                                {"model", calib::to_json(input.projector.model)},
                                {"projector_from_gfx3", calib::to_json(input.projector.from_gfx3)}}}};
    testing::write_file(dir / "calibration.json", calibration.dump());
    if (!write_mesh(surface, dir / "surface.ply", MeshFormat::ply_binary)) throw std::runtime_error("cannot write the surface");
  }
};

TEST(LutExport, WritesOneRowPerCorrespondenceWithEmptyCellsWhereACameraCannotSee) {
  SmallCalibration cal;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "lut", "export", "--lut", (cal.dir / "lut.bin").string(), "--format",
                             "csv", "--out", (cal.dir / "lut.csv").string()});
  ASSERT_EQ(result.exit_code, 0) << "signal " << result.signal << ": " << result.err;
  std::istringstream csv(testing::read_file(cal.dir / "lut.csv"));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "left_x,left_y,right_x,right_y,projector_u,projector_v,x_mm,y_mm,z_mm");  // names from calibration.json
  size_t rows = 0, right_empty = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 8) << line;  // 2 x 2 cameras + 2 + 3 columns
    if (line.find(",,,") != std::string::npos) ++right_empty;
  }
  EXPECT_EQ(rows, cal.projector_entries);
  EXPECT_GT(right_empty, 100u);
  EXPECT_LT(right_empty, rows);
}

TEST(LutInfo, NamesTheFileAndTheProblemOfADamagedTable) {
  SmallCalibration cal;
  auto good = run_program({TOUCHSHELL_TOOL_PATH, "lut", "info", "--lut", (cal.dir / "lut.bin").string()});
  ASSERT_EQ(good.exit_code, 0) << good.err;
  EXPECT_NE(good.out.find("board \"small\""), std::string::npos) << good.out;
  std::string bytes = testing::read_file(cal.dir / "lut.bin");
  bytes[bytes.size() / 2] = static_cast<char>(bytes[bytes.size() / 2] ^ 0x44);
  testing::write_file(cal.dir / "bad.bin", bytes);
  auto bad = run_program({TOUCHSHELL_TOOL_PATH, "lut", "info", "--lut", (cal.dir / "bad.bin").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find((cal.dir / "bad.bin").string() + ": checksum mismatch"), std::string::npos) << bad.err;
}

TEST(Export, WritesEngineCalibrationAndTheSurfaceAsGltf) {
  SmallCalibration cal;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "export", "--calibration", cal.dir.path().string(), "--out",
                             (cal.dir / "out").string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  const json engines = json::parse(testing::read_file(cal.dir / "out/engines.json"));
  ASSERT_EQ(engines.at("cameras").size(), 2u);
  const auto& p = engines.at("projector");
  EXPECT_EQ(p.at("name"), "proj0");
  // The projector sits at (0, -20, -20) mm in GFX3 (y down): Unity mirrors y, in metres.
  EXPECT_NEAR(p.at("unity").at("position_m").at(1).get<double>(), 0.020, 1e-9);
  EXPECT_NEAR(p.at("unity").at("position_m").at(2).get<double>(), -0.020, 1e-9);
  // Unreal: x forward (GFX3 z), y right (GFX3 x), z up (-GFX3 y), centimetres.
  EXPECT_NEAR(p.at("unreal").at("location_cm").at(0).get<double>(), -2.0, 1e-9);
  EXPECT_NEAR(p.at("unreal").at("location_cm").at(2).get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(p.at("unity").at("physical_camera").at("vertical_fov_deg").get<double>(), 2 * std::atan(90.0 / 400) * 180 / M_PI, 1e-9);
  const std::string glb = testing::read_file(cal.dir / "out/surface.glb");
  ASSERT_GT(glb.size(), 12u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  auto obj = read_mesh(cal.dir / "out/surface.obj");
  ASSERT_TRUE(obj) << obj.error().message;
  EXPECT_EQ(obj->triangles.size(), cal.surface.triangles.size());
}

TEST(Export, SaysWhatIsMissing) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "export", "--calibration", dir.path().string(), "--out", (dir / "out").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("calibration.json: cannot read"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace touchshell
