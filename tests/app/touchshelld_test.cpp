// touchshelld as a process: starts on the sim board, stops on SIGTERM and SIGINT, refuses a
// malformed board with the field named.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "test_support.h"
#include "touchshell/app/daemon.h"

extern char** environ;

namespace touchshell {
namespace {

using testing::TempDir;

struct Daemon {
  pid_t pid = -1;
  std::filesystem::path log;
};

Daemon start(const TempDir& dir, const std::filesystem::path& board) {
  Daemon d;
  d.log = dir / "daemon.log";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, d.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  // A store of its own, and no first-boot calibration: these tests are about the process.
  std::string path = TOUCHSHELLD_PATH, flag = "--board", board_arg = board.string(), state = "--state-dir", state_arg = (dir / "state").string(),
              first = "--first-boot-calibration", off = "false";
  char* argv[] = {path.data(), flag.data(), board_arg.data(), state.data(), state_arg.data(), first.data(), off.data(), nullptr};
  EXPECT_EQ(posix_spawn(&d.pid, path.c_str(), &actions, nullptr, argv, environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return d;
}

// Waits until the log contains `text` (the daemon is ready) or the timeout passes.
bool wait_for_log(const Daemon& d, const std::string& text, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (testing::read_file(d.log).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// The exit status, or -1 if the process was still running after `timeout` (then killed).
int wait_exit(pid_t pid, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

class StopSignal : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(Signals, StopSignal, ::testing::Values(SIGTERM, SIGINT),
                         [](const auto& test_info) { return test_info.param == SIGTERM ? "SIGTERM" : "SIGINT"; });

TEST_P(StopSignal, RunsOnTheSimBoardAndStopsCleanly) {
  TempDir dir;
  Daemon d = start(dir, testing::source_dir() / "board" / "sim" / "board.json");
  ASSERT_TRUE(wait_for_log(d, "Waiting for SIGTERM", std::chrono::seconds(60)))
      << testing::read_file(d.log);
  ASSERT_EQ(kill(d.pid, GetParam()), 0);
  // DESIGN: a SIGTERM stops the daemon within 2 s.
  EXPECT_EQ(wait_exit(d.pid, std::chrono::seconds(2)), app::kExitOk) << testing::read_file(d.log);
  const std::string log = testing::read_file(d.log);
  EXPECT_NE(log.find("board 'sim': 4 camera(s), 1 projector(s), 8 GPIO line(s)"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped cleanly"), std::string::npos) << log;
}

TEST(Touchshelld, RefusesAMalformedBoardNamingTheField) {
  TempDir dir;
  auto doc = nlohmann::json::parse(testing::read_file(testing::source_dir() / "board/sim/board.json"));
  doc["cameras"][2]["resolution"] = "640x480";
  testing::write_file(dir / "board.json", doc.dump());
  Daemon d = start(dir, dir / "board.json");
  EXPECT_EQ(wait_exit(d.pid, std::chrono::seconds(20)), app::kExitConfig);
  EXPECT_NE(testing::read_file(d.log).find("cameras[2].resolution: expected [width, height]"),
            std::string::npos)
      << testing::read_file(d.log);
}

TEST(Touchshelld, DeliversSimulatedFramesInRealTime) {
  // --run-for past the first frame-rate report (every 5 s).
  TempDir dir;
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--run-for", "7", "--board", (testing::source_dir() / "board/sim").string(),
                                      "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false"});
  EXPECT_EQ(result.exit_code, app::kExitOk) << result.err;
  const auto at = result.err.find("camera cam0: ");
  ASSERT_NE(at, std::string::npos) << result.err;
  // "camera cam0: 59.9 fps, 0 dropped": the rate is near 60 on any machine that keeps up;
  // a loaded CI machine may drop a few frames, so only the rate is bounded, loosely.
  const double fps = std::stod(result.err.substr(at + 13));
  EXPECT_GT(fps, 40.0) << result.err.substr(at, 40);
  EXPECT_LT(fps, 61.0) << result.err.substr(at, 40);
}

TEST(Touchshelld, HelpExplainsEveryOption) {
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--help"});
  EXPECT_EQ(result.exit_code, 0);
  for (const char* option : {"--board", "--log", "--run-for", "--version", "--state-dir", "--first-boot-calibration", "--scenario"}) {
    EXPECT_NE(result.out.find(option), std::string::npos) << option;
  }
}

TEST(Touchshelld, BadLogSpecIsAConfigurationError) {
  TempDir dir;
  auto result = testing::run_program({TOUCHSHELLD_PATH, "--log", "bord:debug", "--run-for", "1", "--board", (testing::source_dir() / "board/sim").string(),
                                      "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false"});
  EXPECT_EQ(result.exit_code, app::kExitConfig);
  EXPECT_NE(result.err.find("unknown category 'bord'"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace touchshell
