// touchshelld as a process: starts on the sim board, stops on SIGTERM and SIGINT, refuses a
// malformed board with the field named.
#include <gtest/gtest.h>

#include <regex>
#include <signal.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "test_support.h"
#include "touchshell/app/daemon.h"


namespace touchshell {
namespace {

using testing::TempDir;

// A store of its own, and no first-boot calibration: these tests are about the process.
std::unique_ptr<testing::BackgroundProgram> start(const TempDir& dir, const std::filesystem::path& board) {
  return std::make_unique<testing::BackgroundProgram>(
      std::vector<std::string>{TOUCHSHELLD_PATH, "--board", board.string(), "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false",
                               "--web-port", "0"},
      dir / "daemon.log");
}

class StopSignal : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Signals, StopSignal, ::testing::Values(SIGTERM, SIGINT),
                         [](const auto& test_info) { return test_info.param == SIGTERM ? "SIGTERM" : "SIGINT"; });

TEST_P(StopSignal, RunsOnTheSimBoardAndStopsCleanly) {
  TempDir dir;
  auto d = start(dir, testing::source_dir() / "board" / "sim" / "board.json");
  ASSERT_TRUE(d->wait_for_log("Waiting for SIGTERM", std::chrono::seconds(60))) << d->log();
  ASSERT_TRUE(d->signal(GetParam()));
  // DESIGN: a SIGTERM stops the daemon within 2 s.
  EXPECT_EQ(d->wait_exit(std::chrono::seconds(2)), app::kExitOk) << d->log();
  const std::string log = d->log();
  EXPECT_NE(log.find("board 'sim': 4 camera(s), 1 projector(s), 8 GPIO line(s)"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped cleanly"), std::string::npos) << log;
}

// A board with no simulator: replayed cameras and an offscreen projector, through the same
// real-device path (firmware/hw) a box with V4L2 cameras takes.
TEST(Touchshelld, RunsOnAReplayBoardThroughTheRealDevicePath) {
  TempDir dir;
  const auto recording = dir / "recording";
  auto recorded = testing::run_program({TOUCHSHELL_TOOL_PATH, "record", "--board", (testing::source_dir() / "board/sim").string(), "--out",
                                        recording.string(), "--seconds", "1.5"});
  ASSERT_EQ(recorded.exit_code, 0) << recorded.err;
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--run-for", "6.5", "--board", recording.string(), "--state-dir",
                                      (dir / "state").string(), "--web-port", "0"});
  EXPECT_EQ(result.exit_code, app::kExitOk) << result.err;
  const std::string& log = result.err;
  EXPECT_NE(log.find("camera cam0 (replay): available"), std::string::npos) << log;
  EXPECT_NE(log.find("projector proj0 (offscreen): available"), std::string::npos) << log;
  // No calibration on this store, and no camera calibration nor a jig to make one: calibration
  // needed, saying what to do.
  EXPECT_NE(log.find("boot: calibration_needed (this shell has no calibration yet, and it cannot make one: the cameras are not "
                     "calibrated: calibrate them live from the panel (hold the board file's calibration_target, a checkerboard or "
                     "ChArUco board, in front of them), or photograph a "
                     "checkerboard"),
            std::string::npos)
      << log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(camera cam3: ([0-9.]+) fps)"))) << log;
  EXPECT_GT(std::stod(m[1]), 5) << "the replayed frames reach the capture threads";
  EXPECT_NE(log.find("stopped cleanly"), std::string::npos) << log;
}

TEST(Touchshelld, RefusesAMalformedBoardNamingTheField) {
  TempDir dir;
  auto doc = nlohmann::json::parse(testing::read_file(testing::source_dir() / "board/sim/board.json"));
  doc["cameras"][2]["resolution"] = "640x480";
  testing::write_file(dir / "board.json", doc.dump());
  auto d = start(dir, dir / "board.json");
  EXPECT_EQ(d->wait_exit(std::chrono::seconds(20)), app::kExitConfig);
  EXPECT_NE(d->log().find("cameras[2].resolution: expected [width, height]"), std::string::npos) << d->log();
}

TEST(Touchshelld, DeliversSimulatedFramesInRealTime) {
  // --run-for past the first frame-rate report (every 5 s).
  TempDir dir;
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--run-for", "7", "--board", (testing::source_dir() / "board/sim").string(),
                                      "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false", "--web-port", "0"});
  EXPECT_EQ(result.exit_code, app::kExitOk) << result.err;
  // "camera cam0: 59.9 fps, 0 dropped in 5.2 s". The sim camera keeps real time as a camera does:
  // a frame its reader was too slow for is lost and counted as dropped. So frames and drops
  // together advance at 60 a second on any machine, and a loaded one (CI runs the browser
  // test beside this) only moves frames into the drops.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(result.err, m, std::regex(R"(camera cam0: ([0-9.]+) fps, ([0-9]+) dropped in ([0-9.]+) s)"))) << result.err;
  const double fps = std::stod(m[1]), dropped = std::stod(m[2]), seconds = std::stod(m[3]);
  EXPECT_GT(fps, 10.0) << m[0] << ": the frames reach the capture thread";
  EXPECT_LT(fps, 61.0) << m[0];
  const double paced = fps + dropped / seconds;
  EXPECT_GT(paced, 50.0) << m[0] << ": the camera fell behind real time";
  EXPECT_LT(paced, 62.0) << m[0];
}

TEST(Touchshelld, HelpExplainsEveryOption) {
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--help"});
  EXPECT_EQ(result.exit_code, 0);
  for (const char* option : {"--board", "--log", "--run-for", "--version", "--state-dir", "--first-boot-calibration", "--scenario", "--web-port", "--web-root", "--no-web"}) {
    EXPECT_NE(result.out.find(option), std::string::npos) << option;
  }
}

TEST(Touchshelld, BadLogSpecIsAConfigurationError) {
  TempDir dir;
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--log", "bord:debug", "--run-for", "1", "--board", (testing::source_dir() / "board/sim").string(),
                                      "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false", "--web-port", "0"});
  EXPECT_EQ(result.exit_code, app::kExitConfig);
  EXPECT_NE(result.err.find("unknown category 'bord'"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace touchshell

namespace touchshell::app {
namespace {

// The KMS projector cannot run here (no display), but what it says when it cannot open is
// what a technician reads on a box with the wrong card in its board file.
TEST(Touchshelld, AKmsProjectorThatCannotOpenStopsTheDaemonNamingTheDevice) {
  testing::TempDir dir;
  auto doc = nlohmann::json::parse(testing::read_file(testing::source_dir() / "board/sim/board.json"));
  doc.erase("sim");
  doc.erase("gpio");
  doc.erase("shells");  // their sim shells need a sim board
  for (auto& c : doc["cameras"]) {
    c["backend"] = "replay";
    c["device"] = (dir / "no-recording").string();
  }
  doc["projectors"][0] = {{"name", "proj0"}, {"backend", "kms"}, {"device", (dir / "card9").string()}, {"resolution", {1920, 1080}}};
  doc["storage"] = {{"directory", (dir / "state").string()}};
  testing::write_file(dir / "board.json", doc.dump());
  auto d = start(dir, dir / "board.json");
  EXPECT_EQ(d->wait_exit(std::chrono::seconds(30)), app::kExitConfig) << d->log();
  EXPECT_NE(d->log().find("projector proj0"), std::string::npos) << d->log();
  EXPECT_NE(d->log().find((dir / "card9").string()), std::string::npos) << d->log();
}

}  // namespace
}  // namespace touchshell::app
