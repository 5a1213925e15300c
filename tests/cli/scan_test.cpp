// touchshell calibrate scan and its evaluation on the simulated shells.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <map>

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

// Each shell held at about 1.5 times the worst of its board's seeds 1 to 3 (the reliable
// fraction at 1.5 times its shortfall), or at the issue's bounds (>= 90 % reliable, mean
// 0.3 mm, p95 1 mm) where those are tighter; measured 2026-12-21, docs/calibration.md.
ScanBounds scan_bounds(const std::string& board) {
  // 100 % reliable; surface 0.095 / 0.274-0.280 mm.
  if (board == "sim") return {0.995, 0.14, 0.42};
  // 100 %; 0.066-0.067 / 0.191-0.193 mm.
  if (board == "sim-cartoon") return {0.995, 0.1, 0.29};
  // 100 %; 0.028-0.029 / 0.068-0.071 mm.
  if (board == "sim-plane") return {0.995, 0.045, 0.11};
  // 95.8-96.1 %; 0.225-0.234 / 0.630-0.648 mm.
  if (board == "sim-igea") return {0.937, 0.35, 0.97};
  // 93.5-93.9 %; 0.241-0.250 / 0.847-0.909 mm: the issue's bounds are the tighter.
  return kIssueScanBounds;
}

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

  expect_scan_within(board, dir.path(), scan_bounds(GetParam()));
}

// The second strategy on the default head: seeds 1 to 3 reliable 98.5-98.7 % (of half the
// circles' points), surface 0.091-0.094 / 0.292-0.311 mm; held at about 1.5 times that.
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
  expect_scan_within(board, dir.path(), {0.978, 0.14, 0.47});
}

// --save-capture writes every frame the scan decoded; --from-capture decodes that folder
// again with no devices and no board, to the same scan: a field failure sent in reproduces.
TEST(Scan, ASavedCaptureDecodesAgainToTheSameScan) {
  testing::TempDir dir;
  write_true_cameras("sim", dir / "live");
  write_true_cameras("sim", dir / "replayed");
  const std::string board = (testing::source_dir() / "board/sim").string();
  auto live = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board", board, "--calibration", (dir / "live").string(),
                           "--save-capture", (dir / "capture").string()});
  ASSERT_EQ(live.exit_code, 0) << live.err;
  const json index = json::parse(testing::read_file(dir / "capture/index.json"));
  EXPECT_EQ(index.at("strategy"), "circles");
  EXPECT_EQ(index.at("cameras").size(), 4u);
  EXPECT_EQ(index.at("patterns").size(), 51u);
  EXPECT_EQ(index.at("patterns")[0].at("timestamps_ns").size(), 4u);
  EXPECT_GE(index.at("display_latency_frames").get<int>(), 1);
  auto replayed = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--calibration", (dir / "replayed").string(), "--from-capture",
                               (dir / "capture").string()});
  ASSERT_EQ(replayed.exit_code, 0) << replayed.err;
  const json a = json::parse(testing::read_file(dir / "live/report.json")).at("scan");
  const json b = json::parse(testing::read_file(dir / "replayed/report.json")).at("scan");
  EXPECT_EQ(a.at("capture").at("from"), "devices");
  EXPECT_EQ(b.at("capture").at("from"), "capture");
  for (const char* key : {"circles_detected", "circles_triangulated", "circles_reliable", "triangulation_rms_px", "display_latency_frames",
                          "surface_vertices"}) {
    EXPECT_EQ(a.at(key), b.at(key)) << key;
  }
  // The same points and surface to the bit, so the projector and the table made from them
  // are the same too.
  EXPECT_EQ(testing::read_file(dir / "live/circles.json"), testing::read_file(dir / "replayed/circles.json"));
  EXPECT_EQ(testing::read_file(dir / "live/surface.ply"), testing::read_file(dir / "replayed/surface.ply"));
  // A capture whose camera folder is gone is refused, naming a missing image.
  std::filesystem::remove_all(dir / "capture/cam3");
  auto broken = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--calibration", (dir / "replayed").string(), "--from-capture",
                             (dir / "capture").string()});
  EXPECT_EQ(broken.exit_code, 1);
  EXPECT_NE(broken.err.find("/cam3/"), std::string::npos) << broken.err;
  EXPECT_NE(broken.err.find(".png: missing"), std::string::npos) << broken.err;
}

// The same rig seen through the real V4L2 backend scans to the same points as through the
// sim cameras directly: the V4L2 path (negotiation, stride, buffers, timestamps) loses
// nothing and shifts no frame.
TEST(Scan, ThroughTheV4l2BackendTheScanIsTheSimBoards) {
  testing::TempDir dir;
  write_true_cameras("sim", dir / "sim");
  write_true_cameras("sim-v4l2", dir / "v4l2");
  for (const char* board : {"sim", "sim-v4l2"}) {
    auto scan = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board", (testing::source_dir() / "board" / board).string(),
                             "--calibration", (dir / (std::string(board) == "sim" ? "sim" : "v4l2")).string()});
    ASSERT_EQ(scan.exit_code, 0) << scan.err;
  }
  EXPECT_EQ(testing::read_file(dir / "sim/circles.json"), testing::read_file(dir / "v4l2/circles.json"));
  EXPECT_EQ(testing::read_file(dir / "sim/surface.ply"), testing::read_file(dir / "v4l2/surface.ply"));
}

// The scan profile's exposure reaches the cameras through V4L2's controls: at 4 ms in place
// of the sim's 8 ms the cameras see half the light, and the log says what each driver set;
// the sensing profile is set back after.
TEST(Scan, TheScanProfilesExposureChangesWhatTheCamerasSee) {
  testing::TempDir dir;
  json board = json::parse(testing::read_file(testing::source_dir() / "board/sim-v4l2/board.json"));
  for (auto& camera : board.at("cameras")) {
    camera["controls"] = {{"sensing", {{"exposure_us", 2000}}}, {"scan", {{"exposure_us", 4000}, {"gain", 100}}}};
  }
  std::filesystem::create_directories(dir / "board");
  testing::write_file(dir / "board/board.json", board.dump(2));
  std::map<std::string, double> brightness;
  for (const std::string which : {"as_shipped", "at_4ms"}) {
    write_true_cameras("sim-v4l2", dir / which);
    const std::string path = which == "at_4ms" ? (dir / "board").string() : (testing::source_dir() / "board/sim-v4l2").string();
    auto scan = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board", path, "--calibration", (dir / which).string(), "--save-capture",
                             (dir / which / "capture").string()});
    ASSERT_EQ(scan.exit_code, 0) << scan.err;
    brightness[which] = cv::mean(cv::imread((dir / which / "capture/cam0/shift0_full.png").string(), cv::IMREAD_GRAYSCALE))[0];
    if (which == "at_4ms") {
      EXPECT_NE(scan.err.find("(user-space V4L2 over sim camera cam2): auto modes off, exposure 4000 us (asked 4000), gain 100 (asked 100)"),
                std::string::npos)
          << scan.err;
      EXPECT_NE(scan.err.find("camera cam2: sensing profile: exposure 2000 us (asked 2000)"), std::string::npos) << scan.err;
    }
  }
  EXPECT_NEAR(brightness["at_4ms"], brightness["as_shipped"] / 2, 0.1 * brightness["as_shipped"]);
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
