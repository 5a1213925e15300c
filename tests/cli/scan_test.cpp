// touchshell calibrate scan and its evaluation on the simulated shells.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "scan_bounds.h"
#include "test_support.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/sim/rig.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;


// cameras.json from the simulator's true cameras: isolates the scan from camera calibration,
// whose own test (calibrate_test) holds it to hundredths of a degree on this rig.
void write_true_cameras(const std::string& board_name, const std::filesystem::path& dir) {
  auto board = load_board(testing::source_dir() / "board" / board_name);
  ASSERT_TRUE(board) << board.error().message;
  SteppedClock clock;
  auto rig = sim::Rig::create(*board, clock);
  ASSERT_TRUE(rig) << rig.error().message;
  calib::CameraRigCalibration cameras;
  const Rigid3d rig_from_gfx3 = (*rig)->truth().gfx3_from_rig().inverse();
  for (const auto& c : (*rig)->truth().cameras()) {
    calib::CalibratedCamera cam;
    cam.name = c.name;
    cam.model = c.model;
    cam.camera_from_gfx3 = c.camera_from_rig * rig_from_gfx3;
    cameras.cameras.push_back(cam);
  }
  ASSERT_TRUE(calib::write_camera_files(cameras, dir));
}

class Scan : public ::testing::TestWithParam<std::string> {};

// The issue's bounds on every shell: >= 90 % reliable, no wrong ID, mean <= 0.3 mm, p95 <= 1 mm.
INSTANTIATE_TEST_SUITE_P(Shells, Scan,
                         ::testing::Values("sim", "sim-cartoon", "sim-plane", "sim-igea", "sim-suzanne"),
                         [](const auto& test_info) { return test_info.param == "sim" ? std::string("head") : test_info.param.substr(4); });

TEST_P(Scan, MeetsItsBoundsAgainstTheTruth) {
  if (GetParam() == "sim-igea" || GetParam() == "sim-suzanne") {
    TOUCHSHELL_REQUIRE_SHARED_MESH(mesh, GetParam().substr(4) + ".obj");
  }
  testing::TempDir dir;
  write_true_cameras(GetParam(), dir.path());
  const std::string board = (testing::source_dir() / "board" / GetParam()).string();
  auto scan = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(scan.exit_code, 0) << scan.err;
  for (const char* file : {"surface.ply", "surface.obj", "circles.json", "pictures/surface.png", "pictures/decoded_cam0.png"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  }
  const json report = json::parse(testing::read_file(dir / "report.json"));
  const auto& s = report.at("scan");
  EXPECT_EQ(s.at("circles_projected").get<int>(), 4410);
  EXPECT_EQ(s.at("circles_detected").size(), 4u);
  EXPECT_LE(s.at("triangulation_rms_px").get<double>(), 0.3);
  for (const char* key : {"scan_capture", "decode", "triangulation_and_surface"}) {
    EXPECT_TRUE(report.at("timings_s").contains(key)) << key;
  }

  expect_scan_within_issue_bounds(board, dir.path());
}

// The second strategy on the default head, held to the same bounds as the circles.
TEST(Scan, GrayCodeMeetsTheBoundsOnTheDefaultHead) {
  testing::TempDir dir;
  write_true_cameras("sim", dir.path());
  const std::string board = (testing::source_dir() / "board/sim").string();
  auto scan = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board", board, "--calibration",
                           dir.path().string(), "--strategy", "gray"});
  ASSERT_EQ(scan.exit_code, 0) << scan.err;
  const json report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_EQ(report.at("scan").at("strategy"), "gray");
  EXPECT_EQ(report.at("scan").at("images").get<int>(), 46);
  expect_scan_within_issue_bounds(board, dir.path());
}

TEST(Scan, NeedsCalibratedCamerasFirst) {
  testing::TempDir dir;
  auto scan = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board",
                           (testing::source_dir() / "board/sim").string(), "--calibration", dir.path().string()});
  EXPECT_EQ(scan.exit_code, 1);
  EXPECT_NE(scan.err.find("run 'touchshell calibrate cameras"), std::string::npos) << scan.err;
}

}  // namespace
}  // namespace touchshell
