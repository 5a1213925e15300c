// touchshell calibrate cameras and touchshell eval calibration, as a technician runs them on
// the simulated bench: the acceptance bounds of camera calibration.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "scan_bounds.h"
#include "test_support.h"

namespace touchshell {
namespace {

using nlohmann::json;
using testing::run_program;

// The whole of calibration stage I on the default head: cameras from the jig, then the scan
// on those cameras, both against the truth.
TEST(CalibrateCameras, SimBenchMeetsTheBoundsAgainstTheTruth) {
  testing::TempDir dir;
  const std::string board = (testing::source_dir() / "board/sim").string();
  auto calibrate = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--board", board, "--out", dir.path().string()});
  ASSERT_EQ(calibrate.exit_code, 0) << calibrate.err;
  for (const char* file : {"cameras.json", "report.json", "camera_cam0.yml", "camera_cam3.yml"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / file)) << file;
  }
  const json report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_TRUE(report.at("ok").get<bool>());
  EXPECT_TRUE(report.at("failures").empty());
  ASSERT_EQ(report.at("cameras").size(), 4u);
  for (const auto& c : report.at("cameras")) {
    EXPECT_LE(c.at("rms_px").get<double>(), 0.3) << c.at("name");  // the issue's bound
  }
  EXPECT_TRUE(report.at("timings_s").contains("camera_calibration"));

  auto eval = run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const json truth = json::parse(testing::read_file(dir / "truth.json"));
  ASSERT_EQ(truth.at("cameras").size(), 4u);
  for (const auto& c : truth.at("cameras")) {
    SCOPED_TRACE(c.at("name").get<std::string>());
    EXPECT_LE(c.at("focal_error_pct").get<double>(), 0.5);
    EXPECT_LE(c.at("principal_point_error_px").get<double>(), 2.0);
    EXPECT_LE(c.at("rotation_error_deg").get<double>(), 0.1);
    EXPECT_LE(c.at("translation_error_mm").get<double>(), 0.5);
  }

  auto scan = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "scan", "--board", board, "--calibration", dir.path().string()});
  ASSERT_EQ(scan.exit_code, 0) << scan.err;
  expect_scan_within_issue_bounds(board, dir.path());
  const json scan_report = json::parse(testing::read_file(dir / "report.json"));
  EXPECT_TRUE(scan_report.at("ok").get<bool>());
  EXPECT_EQ(scan_report.at("cameras").size(), 4u);  // the camera part is kept
}

TEST(CalibrateCameras, WithoutABoardNeedsTheCheckerboardSize) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--images", dir.path().string(), "--out",
                             (dir / "out").string()});
  EXPECT_EQ(result.exit_code, 2);
  EXPECT_NE(result.err.find("--squares"), std::string::npos) << result.err;
}

TEST(CalibrateCameras, AnEmptyImageFolderSaysSo) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "calibrate", "cameras", "--images", dir.path().string(),
                             "--squares", "10,7", "--square-mm", "25", "--out", (dir / "out").string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("no images"), std::string::npos) << result.err;
}

TEST(EvalCalibration, NeedsASimBoardAndACalibration) {
  testing::TempDir dir;
  auto result = run_program({TOUCHSHELL_TOOL_PATH, "eval", "calibration", "--board",
                             (testing::source_dir() / "board/sim").string(), "--calibration", dir.path().string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("cameras.json: cannot read"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace touchshell
