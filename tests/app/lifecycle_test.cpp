// touchshelld's life cycle on the sim board: the first boot calibrates and trains, taking
// touches from a scenario and storing the session; the next boot trains straight away; the
// recalibrate button's long press recalibrates in the field; a damaged lookup table on disk
// boots into "calibration needed" with the reason; a failed recalibration leaves the old
// calibration active.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <thread>

#include "test_support.h"
#include "touchshell/app/training.h"
#include "touchshell/store/store.h"

namespace touchshell {
namespace {

// touchshelld on the sim board with its state in `state`; `extra` adds options.
std::vector<std::string> daemon_argv(const std::filesystem::path& state, bool scenario, const std::string& env, std::vector<std::string> extra = {},
                                     const std::string& board = "sim") {
  std::vector<std::string> argv = {TOUCHSHELLD_PATH, "--board", (testing::source_dir() / "board" / board).string(), "--state-dir", state.string(),
                                   "--web-port", "0"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  if (scenario) argv.insert(argv.end(), {"--scenario", (testing::source_dir() / "board/sim/scenarios/drag-and-spread.json").string()});
  if (!env.empty()) argv.insert(argv.begin(), {"/usr/bin/env", env});
  return argv;
}

testing::ProgramResult run_daemon(const std::filesystem::path& state, double seconds, bool scenario, const std::string& env = "") {
  return testing::run_program(daemon_argv(state, scenario, env, {"--run-for", std::to_string(seconds)}));
}

// The daemon until `milestone` is in its log and `linger` after, then stopped with SIGTERM as
// systemd stops it. Milestones, not fixed run times: a loaded machine calibrates in 20 s or
// in 60, and the test should look at the same things either way.
testing::ProgramResult run_daemon_until(const std::filesystem::path& state, const std::string& milestone, std::chrono::seconds linger, bool scenario,
                                        const std::string& env = "") {
  static int runs = 0;
  testing::BackgroundProgram daemon(daemon_argv(state, scenario, env), state.parent_path() / ("daemon-" + std::to_string(++runs) + ".log"));
  const bool reached = daemon.wait_for_log(milestone, std::chrono::minutes(5));
  if (reached) std::this_thread::sleep_for(linger);
  daemon.signal(SIGTERM);
  testing::ProgramResult result;
  result.exit_code = daemon.wait_exit(std::chrono::seconds(30));
  result.err = daemon.log();
  EXPECT_TRUE(reached) << "'" << milestone << "' never came:\n" << result.err;
  return result;
}

// The folders calibrations left under the state (the cancelled one's must be gone).
size_t calibration_folders(const std::filesystem::path& state) {
  std::error_code ec;
  if (!std::filesystem::is_directory(state / "calibrations", ec)) return 0;
  size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(state / "calibrations")) n += e.is_directory() ? 1 : 0;
  return n;
}

// `touchshell store check` on the state: the database and every blob whole.
void expect_store_whole(const std::filesystem::path& state) {
  auto check = testing::run_program({TOUCHSHELL_TOOL_PATH, "store", "check", "--dir", state.string()});
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
}

TEST(Lifecycle, FirstBootCalibratesTheNextTrainsAtOnceTheButtonRecalibratesADamagedTableIsRefused) {
  testing::TempDir dir;
  const std::filesystem::path state = dir / "state";
  // 1. First boot: calibrate (20-60 s), then train with the scenario's fingers. They start
  // once the background is learnt, about 1 s into training, and lift 2.4 s later; 8 s of
  // training leaves the patient time to answer.
  auto first = run_daemon_until(state, "training mode: session", std::chrono::seconds(8), true);
  ASSERT_EQ(first.exit_code, 0) << first.err;
  EXPECT_NE(first.err.find("boot: calibrating (first boot"), std::string::npos) << first.err;
  EXPECT_NE(first.err.find("after calibration: training"), std::string::npos) << first.err;
  EXPECT_NE(first.err.find("stopped cleanly"), std::string::npos);
  {
    auto store = store::Store::open(state);
    ASSERT_TRUE(store) << store.error().message;
    const auto calibrations = *(*store)->calibrations("human");
    ASSERT_EQ(calibrations.size(), 1u);
    EXPECT_EQ(calibrations[0].status, store::CalibrationStatus::active);
    EXPECT_TRUE(calibrations[0].metrics.value("ok", false));
    const auto sessions = *(*store)->sessions();
    ASSERT_EQ(sessions.size(), 1u);
    EXPECT_TRUE(sessions[0].ended.has_value());
    const auto events = *(*store)->events(sessions[0].id);
    int downs = 0, answers = 0;
    for (const auto& e : events) {
      if (e.kind == "touch" && e.detail.at("phase") == "down") {
        ++downs;
        EXPECT_NE(e.region, "none");  // the scenario touches the face
      }
      answers += e.kind == "response_started";
    }
    EXPECT_GE(downs, 3) << "the scenario's fingers were not felt";
    EXPECT_GE(answers, 1) << "the patient never answered";
  }
  // 2. The next boot goes straight to training with the stored calibration.
  auto second = run_daemon(state, 6, false);
  ASSERT_EQ(second.exit_code, 0) << second.err;
  EXPECT_NE(second.err.find("boot: training"), std::string::npos) << second.err;
  EXPECT_EQ(second.err.find("calibrating"), std::string::npos);
  // 3. The recalibrate button held for 2.5 s (the sim line driven by a test hook): training
  // pauses for a field recalibration and resumes on the new calibration once it passes.
  auto third_boot = run_daemon_until(state, "after calibration: training", std::chrono::seconds(1), false, "TOUCHSHELL_TEST_PRESS_BUTTON_AT_S=2");
  ASSERT_EQ(third_boot.exit_code, 0) << third_boot.err;
  EXPECT_NE(third_boot.err.find("recalibration requested by the button"), std::string::npos) << third_boot.err;
  EXPECT_NE(third_boot.err.find("keeping the cameras of"), std::string::npos) << third_boot.err;
  EXPECT_NE(third_boot.err.find("after calibration: training"), std::string::npos) << third_boot.err;
  EXPECT_EQ(third_boot.err.find("checkerboard pose"), std::string::npos) << "the button recalibrated the cameras too";
  {
    auto store = store::Store::open(state);
    ASSERT_TRUE(store);
    const auto calibrations = *(*store)->calibrations("human");
    ASSERT_EQ(calibrations.size(), 2u);
    EXPECT_EQ(calibrations[0].status, store::CalibrationStatus::active);  // the new one
    EXPECT_EQ(calibrations[1].status, store::CalibrationStatus::retired);
    // The cameras did not move: the new calibration has the old one's camera calibration.
    EXPECT_EQ(testing::read_file(std::filesystem::path(calibrations[0].folder) / "cameras.json"),
              testing::read_file(std::filesystem::path(calibrations[1].folder) / "cameras.json"));
    EXPECT_NE(testing::read_file(std::filesystem::path(calibrations[0].folder) / "lut.bin"),
              testing::read_file(std::filesystem::path(calibrations[1].folder) / "lut.bin"));
  }
  // 3b. The button again, and SIGTERM during its scan: the daemon exits 0 within 2 s, the
  // calibration's folder is gone, and the store is whole with the same calibration active.
  {
    int64_t active_before = 0;
    {
      auto store = store::Store::open(state);
      ASSERT_TRUE(store);
      active_before = (*(*store)->active_calibration("human"))->id;
    }
    const size_t folders_before = calibration_folders(state);
    testing::BackgroundProgram stopped(daemon_argv(state, false, "TOUCHSHELL_TEST_PRESS_BUTTON_AT_S=1"), dir / "daemon-stopped.log");
    ASSERT_TRUE(stopped.wait_for_log("pattern 5 of", std::chrono::minutes(3))) << stopped.log();
    stopped.signal(SIGTERM);
    EXPECT_EQ(stopped.wait_exit(std::chrono::seconds(2)), 0) << stopped.log();
    EXPECT_NE(stopped.log().find("cancelling it"), std::string::npos) << stopped.log();
    EXPECT_EQ(calibration_folders(state), folders_before);
    expect_store_whole(state);
    auto store = store::Store::open(state);
    ASSERT_TRUE(store);
    EXPECT_EQ((*(*store)->active_calibration("human"))->id, active_before);
    EXPECT_EQ((*store)->calibrations("human")->size(), 2u);
  }
  // 4. A damaged table on disk: "calibration needed", with the reason, and nothing changed.
  std::string hash;
  {
    auto store = store::Store::open(state);
    ASSERT_TRUE(store);
    hash = (*(*store)->active_calibration("human"))->lut_hash;
    std::string bytes = testing::read_file((*store)->blob_path(hash));
    bytes[bytes.size() / 2] ^= 0x5a;
    testing::write_file((*store)->blob_path(hash), bytes);
  }
  auto third = run_daemon(state, 3, false);
  ASSERT_EQ(third.exit_code, 0) << third.err;
  EXPECT_NE(third.err.find("boot: calibration_needed (the active calibration cannot be used"), std::string::npos) << third.err;
  EXPECT_NE(third.err.find("damaged"), std::string::npos) << third.err;
  EXPECT_EQ(third.err.find("calibrating"), std::string::npos);  // it does not replace a calibration unasked
  auto store = store::Store::open(state);
  ASSERT_TRUE(store);
  EXPECT_EQ((*(*store)->active_calibration("human"))->lut_hash, hash);
  EXPECT_EQ((*store)->sessions()->size(), 5u);  // two sessions on the third boot (before and after the swap), one on 3b's; the refused boot started none
}

// On a board whose cameras are the real V4L2 backend (board/sim-v4l2): the first boot
// calibrates through it and trains; the button's long press recalibrates the scan, the
// projector and the table through it, keeps the camera calibration, and training resumes on
// the new table.
TEST(Lifecycle, OnTheV4l2BackendTheFirstBootAndTheButtonCalibrateAndTrain) {
  testing::TempDir dir;
  const std::filesystem::path state = dir / "state";
  {
    testing::BackgroundProgram first(daemon_argv(state, false, "", {}, "sim-v4l2"), dir / "first.log");
    ASSERT_TRUE(first.wait_for_log("training mode: session", std::chrono::minutes(5))) << first.log();
    first.signal(SIGTERM);
    EXPECT_EQ(first.wait_exit(std::chrono::seconds(10)), 0) << first.log();
    EXPECT_NE(first.log().find("boot: calibrating (first boot"), std::string::npos) << first.log();
    EXPECT_NE(first.log().find("user-space V4L2 over sim camera cam0): GREY 640x480"), std::string::npos) << first.log();
  }
  testing::BackgroundProgram second(daemon_argv(state, false, "TOUCHSHELL_TEST_PRESS_BUTTON_AT_S=2", {}, "sim-v4l2"), dir / "second.log");
  ASSERT_TRUE(second.wait_for_log("after calibration: training", std::chrono::minutes(5))) << second.log();
  // A second session: training started again, on the new table.
  const auto sessions = [&] {
    const std::string log = second.log();
    size_t n = 0;
    for (size_t at = log.find("training mode: session"); at != std::string::npos; at = log.find("training mode: session", at + 1)) ++n;
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (sessions() < 2 && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(sessions(), 2u) << second.log();
  second.signal(SIGTERM);
  EXPECT_EQ(second.wait_exit(std::chrono::seconds(10)), 0) << second.log();
  EXPECT_NE(second.log().find("keeping the cameras of"), std::string::npos) << second.log();
  auto store = store::Store::open(state);
  ASSERT_TRUE(store);
  const auto calibrations = *(*store)->calibrations("human");
  ASSERT_EQ(calibrations.size(), 2u);
  EXPECT_EQ(calibrations[0].status, store::CalibrationStatus::active);
  EXPECT_TRUE(calibrations[0].metrics.value("ok", false));
  EXPECT_EQ(testing::read_file(std::filesystem::path(calibrations[0].folder) / "cameras.json"),
            testing::read_file(std::filesystem::path(calibrations[1].folder) / "cameras.json"));
}

// SIGTERM in each stage of a first boot's calibration (the cameras on the jig, the scan, the
// projector and the table): touchshelld exits 0 within 2 s (systemd's TimeoutStopSec=5
// would kill it otherwise), the calibration's folder is removed, no calibration is stored,
// and the store is whole.
TEST(Lifecycle, SigtermInEachCalibrationStageStopsWithinTwoSeconds) {
  for (const char* milestone : {"checkerboard pose 3 of", "pattern 5 of", "step 3/3"}) {
    SCOPED_TRACE(milestone);
    testing::TempDir dir;
    const std::filesystem::path state = dir / "state";
    testing::BackgroundProgram daemon(daemon_argv(state, false, ""), dir / "daemon.log");
    ASSERT_TRUE(daemon.wait_for_log(milestone, std::chrono::minutes(3))) << daemon.log();
    daemon.signal(SIGTERM);
    EXPECT_EQ(daemon.wait_exit(std::chrono::seconds(2)), 0) << daemon.log();
    EXPECT_NE(daemon.log().find("calibration cancelled"), std::string::npos) << daemon.log();
    EXPECT_EQ(calibration_folders(state), 0u);
    expect_store_whole(state);
    auto store = store::Store::open(state);
    ASSERT_TRUE(store);
    EXPECT_TRUE((*store)->calibrations("human")->empty());
  }
}

TEST(Lifecycle, AFailedRecalibrationLeavesTheOldOneActive) {
  testing::TempDir dir;
  auto store = store::Store::open(dir / "state");
  ASSERT_TRUE(store);
  const int64_t old = *(*store)->add_calibration("human", *(*store)->put_blob("old table"), "old", {{"ok", true}}, 1);
  ASSERT_TRUE((*store)->activate_calibration(old));
  std::vector<std::string> progress;
  // A calibration that fails: the tool exits non-zero and leaves no passing report.
  const app::CalibrationRequest request{"/bin/false", testing::source_dir() / "board/sim/board.json", dir / "new", "human", {}, false, {}};
  const Status failed = app::calibrate_into_store(request, **store, [&](const std::string& l) { progress.push_back(l); });
  ASSERT_FALSE(failed);
  EXPECT_NE(failed.error().message.find("the previous calibration stays active"), std::string::npos) << failed.error().message;
  EXPECT_EQ((*(*store)->active_calibration("human"))->id, old);
  EXPECT_EQ((*store)->calibrations("human")->size(), 1u);
}

TEST(Lifecycle, BootDecisions) {
  using app::BootState;
  EXPECT_EQ(app::decide_boot(true, {}, true).state, BootState::training);
  const auto broken = app::decide_boot(true, make_error("lut.bin: checksum mismatch"), true);
  EXPECT_EQ(broken.state, BootState::calibration_needed);  // never on a broken calibration, never replaced unasked
  EXPECT_NE(broken.reason.find("checksum mismatch"), std::string::npos);
  EXPECT_EQ(app::decide_boot(false, make_error("none"), true).state, BootState::calibrating);
  EXPECT_EQ(app::decide_boot(false, make_error("none"), false).state, BootState::calibration_needed);
}

}  // namespace
}  // namespace touchshell
