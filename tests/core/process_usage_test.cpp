// What the status reports of the daemon's process: parsed from /proc's text, and read live.
#include "touchshell/core/process_usage.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <thread>

namespace touchshell {
namespace {

TEST(ProcessUsage, ParsesResidentMemoryAndThreadsAndNamesWhatIsMissing) {
  const auto u = parse_proc_status("Name:\ttouchshelld\nVmPeak:\t  900000 kB\nVmRSS:\t  204800 kB\nThreads:\t23\n");
  ASSERT_TRUE(u) << u.error().message;
  EXPECT_DOUBLE_EQ(u->resident_mb, 200.0);
  EXPECT_EQ(u->threads, 23);
  const auto no_rss = parse_proc_status("Name:\tx\nThreads:\t1\n");
  ASSERT_FALSE(no_rss);
  EXPECT_NE(no_rss.error().message.find("VmRSS"), std::string::npos);
  EXPECT_FALSE(parse_proc_status("VmRSS:\tmany kB\nThreads:\t1\n"));
}

TEST(ProcessUsage, ReadsThisProcessAndSeesAThreadAndAFileMore) {
  const auto before = process_usage();
  ASSERT_TRUE(before) << before.error().message;
  EXPECT_GT(before->resident_mb, 1.0);
  EXPECT_GE(before->open_files, 3) << "stdin, stdout, stderr";
  FILE* f = std::fopen("/proc/self/status", "r");
  ASSERT_NE(f, nullptr);
  std::atomic<bool> stop{false};
  std::thread t([&] {
    while (!stop) std::this_thread::yield();
  });
  const auto during = process_usage();
  stop = true;
  t.join();
  std::fclose(f);
  ASSERT_TRUE(during);
  EXPECT_EQ(during->threads, before->threads + 1);
  EXPECT_EQ(during->open_files, before->open_files + 1);
}

}  // namespace
}  // namespace touchshell
