// touchshelld under systemd: READY=1 and then WATCHDOG=1 pings on the notify socket, the
// pings stop when the main loop hangs, and the unit file passes systemd-analyze verify.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <chrono>
#include <cstring>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "test_support.h"
#include "touchshell/app/notify.h"

namespace touchshell {
namespace {

using Clock = std::chrono::steady_clock;

// A datagram socket standing in for systemd's notify socket.
class NotifySocket {
 public:
  explicit NotifySocket(const std::filesystem::path& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    EXPECT_EQ(bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << std::strerror(errno);
    timeval timeout{0, 50'000};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  }
  ~NotifySocket() { close(fd_); }
  // The messages waiting, in order (each recv waits 50 ms at most).
  std::vector<std::string> waiting() const {
    std::vector<std::string> got;
    char buffer[4096];
    for (ssize_t n; (n = recv(fd_, buffer, sizeof buffer, 0)) > 0;) got.emplace_back(buffer, static_cast<size_t>(n));
    return got;
  }
  // Every message received until `done`, each with when it came.
  std::vector<std::pair<double, std::string>> receive_until(Clock::time_point start, const std::atomic<bool>& done) const {
    std::vector<std::pair<double, std::string>> got;
    char buffer[4096];
    while (!done) {
      const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
      if (n > 0) got.emplace_back(std::chrono::duration<double>(Clock::now() - start).count(), std::string(buffer, static_cast<size_t>(n)));
    }
    return got;
  }

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

std::vector<std::string> daemon_under_notify(const testing::TempDir& dir, double run_for_s, const std::string& stall_after_s) {
  std::vector<std::string> argv = {"/usr/bin/env", "NOTIFY_SOCKET=" + (dir / "notify").string(), "WATCHDOG_USEC=400000"};
  if (!stall_after_s.empty()) argv.push_back("TOUCHSHELL_TEST_STALL_AFTER_S=" + stall_after_s);
  argv.insert(argv.end(), {TOUCHSHELLD_PATH, "--run-for", std::to_string(run_for_s), "--board", (testing::source_dir() / "board/sim").string(),
                           "--state-dir", (dir / "state").string(), "--first-boot-calibration", "false", "--web-port", "0"});
  return argv;
}

// What the notify socket heard while `run` ran, and for 0.2 s after (the last datagrams).
template <typename Run>
std::vector<std::pair<double, std::string>> listen_while(const testing::TempDir& dir, Run run) {
  NotifySocket socket(dir / "notify");
  std::vector<std::pair<double, std::string>> messages;
  const auto start = Clock::now();
  std::atomic<bool> done{false};
  std::thread listener([&] { messages = socket.receive_until(start, done); });
  run();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  done = true;
  listener.join();
  return messages;
}

TEST(Systemd, ReadyThenWatchdogPingsAtHalfTheInterval) {
  testing::TempDir dir;
  const auto messages = listen_while(dir, [&] {
    auto result = testing::run_program(daemon_under_notify(dir, 3.0, ""));
    EXPECT_EQ(result.exit_code, 0) << result.err;
  });
  ASSERT_FALSE(messages.empty());
  EXPECT_EQ(messages.front().second.rfind("READY=1", 0), 0u) << messages.front().second;
  std::vector<double> pings;
  for (const auto& [t, m] : messages) {
    if (m == "WATCHDOG=1") pings.push_back(t);
  }
  // 0.4 s watchdog: a ping every 0.2 s over about 3 s.
  EXPECT_GE(pings.size(), 10u);
  for (size_t k = 1; k < pings.size(); ++k) EXPECT_LT(pings[k] - pings[k - 1], 0.4) << "a gap the watchdog would kill for";
  EXPECT_NE(messages.back().second.find("STOPPING=1"), std::string::npos) << messages.back().second;
}

TEST(Systemd, PingsStopWhenTheMainLoopHangs) {
  testing::TempDir dir;
  // The loop hangs 1 s into its run and says so on the socket; 1.5 s later (seven ping
  // intervals) the test kills it, as systemd's watchdog would. The hang's own message marks
  // it, so a loaded machine's slow start moves nothing the test looks at.
  std::string log;
  const auto messages = listen_while(dir, [&] {
    testing::BackgroundProgram daemon(daemon_under_notify(dir, 30.0, "1.0"), dir / "log.txt");
    const bool hung = daemon.wait_for_log("the main loop hangs now", std::chrono::minutes(2));
    if (hung) std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    daemon.signal(SIGKILL);
    daemon.wait_exit(std::chrono::seconds(10));
    log = daemon.log();
    EXPECT_TRUE(hung) << log;
  });
  // By order of arrival: the socket keeps the daemon's order.
  std::optional<size_t> ready, hang;
  size_t pings_before = 0, pings_after = 0;
  for (size_t k = 0; k < messages.size(); ++k) {
    const std::string& m = messages[k].second;
    if (m.rfind("READY=1", 0) == 0) ready = k;
    if (m == "STATUS=test hook: the main loop hangs now") hang = k;
    if (m == "WATCHDOG=1") ++(hang ? pings_after : pings_before);
  }
  ASSERT_TRUE(ready) << log;
  ASSERT_TRUE(hang && *hang > *ready) << log;
  EXPECT_GT(pings_before, 0u) << "it pinged while the loop ran";
  EXPECT_EQ(pings_after, 0u) << "pings after the loop hung (1.5 s of them would be seven)";
  for (const auto& [t, m] : messages) EXPECT_EQ(m.find("STOPPING=1"), std::string::npos);  // it never got to stop
}

TEST(Systemd, PingIntervalIsHalfTheWatchdog) {
  EXPECT_EQ(app::watchdog_ping_interval(10'000'000).count(), 5'000'000);
  EXPECT_EQ(app::watchdog_ping_interval(100).count(), 1000);  // at least 1 ms
}

// A long step on the main loop (training restarting on a new calibration) stretches the
// watchdog through sd_notify's WATCHDOG_USEC= and sets it back after; before READY or
// without a watchdog it says nothing.
TEST(Systemd, ALongStepStretchesTheWatchdogAndSetsItBack) {
  testing::TempDir dir;
  NotifySocket socket(dir / "notify");
  setenv("NOTIFY_SOCKET", (dir / "notify").c_str(), 1);
  setenv("WATCHDOG_USEC", "400000", 1);
  unsetenv("WATCHDOG_PID");
  app::SystemdNotifier watched = app::SystemdNotifier::from_environment();
  unsetenv("WATCHDOG_USEC");
  app::SystemdNotifier unwatched = app::SystemdNotifier::from_environment();
  // libsystemd reads NOTIFY_SOCKET at each send: it stays set until the end.
  struct Unset {
    ~Unset() { unsetenv("NOTIFY_SOCKET"); }
  } unset;
  { app::WatchdogStretch stretch(watched, std::chrono::seconds(60)); }
  EXPECT_TRUE(socket.waiting().empty()) << "before READY the start timeout applies, not the watchdog";
  watched.ready("training");
  EXPECT_EQ(socket.waiting(), std::vector<std::string>{"READY=1\nSTATUS=training"});
  {
    app::WatchdogStretch stretch(watched, std::chrono::seconds(60));
    EXPECT_EQ(socket.waiting(), std::vector<std::string>{"WATCHDOG=1\nWATCHDOG_USEC=60000000"});
  }
  EXPECT_EQ(socket.waiting(), std::vector<std::string>{"WATCHDOG_USEC=400000\nWATCHDOG=1"});
  ASSERT_TRUE(unwatched.enabled());
  EXPECT_FALSE(unwatched.ping_interval());
  unwatched.ready("training");
  EXPECT_EQ(socket.waiting(), std::vector<std::string>{"READY=1\nSTATUS=training"});
  { app::WatchdogStretch stretch(unwatched, std::chrono::seconds(60)); }
  EXPECT_TRUE(socket.waiting().empty()) << "no watchdog, nothing to stretch";
}

TEST(Systemd, TheUnitPassesSystemdAnalyzeVerify) {
  testing::TempDir dir;
  // The unit as installed runs /usr/bin/touchshelld; verify checks that the program exists,
  // so point it at the one just built.
  std::string unit = testing::read_file(testing::source_dir() / "systemd/touchshelld.service");
  unit = std::regex_replace(unit, std::regex("/usr/bin/touchshelld"), TOUCHSHELLD_PATH);
  testing::write_file(dir / "touchshelld.service", unit);
  // The devices each camera backend opens: V4L2's nodes, and libcamera's media controllers,
  // DMA heap and udev events.
  for (const char* needed : {"Type=notify", "WatchdogSec=", "Restart=on-failure", "ProtectSystem=strict", "StateDirectory=",
                             "DeviceAllow=char-video4linux rw", "DeviceAllow=char-media rw", "DeviceAllow=char-dma_heap rw", "AF_NETLINK",
                             "SupplementaryGroups=", "NoNewPrivileges=yes", "MemoryMax=", "WantedBy=multi-user.target"}) {
    EXPECT_NE(unit.find(needed), std::string::npos) << needed;
  }
  auto result = testing::run_program({"/usr/bin/systemd-analyze", "verify", (dir / "touchshelld.service").string()});
  EXPECT_EQ(result.exit_code, 0) << result.out << result.err;
  EXPECT_EQ(result.err, "") << "systemd-analyze warns";
}

}  // namespace
}  // namespace touchshell
