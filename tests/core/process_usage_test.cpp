// What the status reports of the daemon's process: parsed from /proc's text, and read live.
#include "touchshell/core/process_usage.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdio>
#include <memory>
#include <thread>
#include <vector>

namespace touchshell {
namespace {

TEST(ProcessUsage, ParsesResidentMemoryAndThreadsAndNamesWhatIsMissing) {
  const auto u = parse_proc_status("Name:\ttouchshelld\nVmPeak:\t  900000 kB\nVmRSS:\t  204800 kB\nRssAnon:\t  153600 kB\n"
                                   "RssFile:\t   51200 kB\nRssShmem:\t       0 kB\nThreads:\t23\n");
  ASSERT_TRUE(u) << u.error().message;
  EXPECT_DOUBLE_EQ(u->resident_mb, 200.0);
  EXPECT_DOUBLE_EQ(u->resident_anon_mb, 150.0);
  EXPECT_DOUBLE_EQ(u->resident_file_mb, 50.0);
  EXPECT_EQ(u->threads, 23);
  const auto no_rss = parse_proc_status("Name:\tx\nThreads:\t1\n");
  ASSERT_FALSE(no_rss);
  EXPECT_NE(no_rss.error().message.find("VmRSS"), std::string::npos);
  const auto no_anon = parse_proc_status("VmRSS:\t 1 kB\nRssFile:\t 1 kB\nThreads:\t1\n");
  ASSERT_FALSE(no_anon);
  EXPECT_NE(no_anon.error().message.find("RssAnon"), std::string::npos);
  EXPECT_FALSE(parse_proc_status("VmRSS:\tmany kB\nRssAnon:\t1 kB\nRssFile:\t1 kB\nThreads:\t1\n"));
}

TEST(ProcessUsage, MallocCountsWhatIsHeldAndTrimmingGivesBackWhatIsFree) {
  const auto before = process_usage();
  ASSERT_TRUE(before) << before.error().message;
  // Many small blocks (from the heap, not mmap), then all but the last freed: malloc keeps
  // them free until trimmed.
  std::vector<std::unique_ptr<char[]>> blocks;
  for (int i = 0; i < 40000; ++i) {
    blocks.emplace_back(new char[1000]);
    blocks.back()[0] = static_cast<char>(i);
  }
  const auto held = process_usage();
  EXPECT_GT(held->heap_in_use_mb, before->heap_in_use_mb + 30.0);
  const auto last = std::move(blocks.back());
  blocks.clear();
  const auto freed = process_usage();
  EXPECT_LT(freed->heap_in_use_mb, held->heap_in_use_mb - 30.0);
  EXPECT_GT(freed->heap_free_mb, 30.0) << "malloc keeps the freed blocks (glibc: those below the last one; jemalloc: until they decay)";
  const double resident_before_trim = freed->resident_anon_mb;
  return_free_memory();
  const auto trimmed = process_usage();
  EXPECT_LT(trimmed->resident_anon_mb, resident_before_trim - 20.0) << "malloc_trim gives the free pages back";
}

// core_tests runs under glibc's malloc; jemalloc_tests runs this file again under jemalloc,
// as the daemon does, and the counts above must hold for both.
TEST(ProcessUsage, NamesTheMallocItCounts) {
  const auto usage = process_usage();
  ASSERT_TRUE(usage) << usage.error().message;
  EXPECT_EQ(usage->allocator, TOUCHSHELL_TEST_ALLOCATOR);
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
