// The accuracy test's bookkeeping: a touch per target after it appears, a miss after the
// timeout, and the summary; and the calibration's progress lines.
#include "touchshell/app/accuracy_test.h"

#include <gtest/gtest.h>

#include "touchshell/app/training.h"

namespace touchshell::app {
namespace {

constexpr Nanoseconds kS = 1'000'000'000;

std::vector<AccuracyTarget> two_targets() {
  return {{Eigen::Vector2d(100, 100), Eigen::Vector3f(0, 0, 0), 0.5}, {Eigen::Vector2d(300, 100), Eigen::Vector3f(100, 0, 0), 0.5}};
}

TEST(AccuracyTest, TheFirstTouchAfterATargetAppearsIsItsResult) {
  AccuracyTest test(two_targets(), 0);
  ASSERT_NE(test.current(), nullptr);
  EXPECT_EQ(test.current()->pro2, Eigen::Vector2d(100, 100));
  test.touched(kS / 10, Eigen::Vector2d(500, 500), Eigen::Vector3f(9, 9, 9));  // before show_s: ignored
  test.touched(kS / 2, Eigen::Vector2d(103, 104), Eigen::Vector3f(0, 2, 0));
  test.touched(kS / 2 + 1, Eigen::Vector2d(900, 900), Eigen::Vector3f(0, 50, 0));  // a second touch: ignored
  EXPECT_FALSE(test.advance(kS));                                                  // settling
  ASSERT_TRUE(test.advance(kS / 2 + kS * 18 / 10));
  const AccuracyResult& r = test.results().back();
  EXPECT_FALSE(r.missed);
  EXPECT_DOUBLE_EQ(r.error_px, 5.0);
  EXPECT_FLOAT_EQ(static_cast<float>(r.error_mm), 2.0f);
  EXPECT_EQ(test.current()->pro2, Eigen::Vector2d(300, 100));
}

TEST(AccuracyTest, AnUntouchedTargetIsAMissAfterTheTimeout) {
  AccuracyTest test(two_targets(), 0);
  EXPECT_FALSE(test.advance(3 * kS));
  ASSERT_TRUE(test.advance(4 * kS));
  EXPECT_TRUE(test.results().back().missed);
  ASSERT_TRUE(test.advance(8 * kS));
  EXPECT_TRUE(test.done());
  EXPECT_EQ(test.current(), nullptr);
  const auto summary = accuracy_summary(test.results());
  EXPECT_EQ(summary["missed"], 2);
  EXPECT_FALSE(summary.contains("mean_mm"));
}

TEST(AccuracyTest, TheSummaryHasTheMeanP95AndMaxOfTheHits) {
  std::vector<AccuracyResult> results(20);
  for (int i = 0; i < 20; ++i) {
    results[i].missed = i == 19;
    results[i].error_mm = i + 1;  // 1..19 for the hits
    results[i].error_px = 2;
  }
  const auto s = accuracy_summary(results);
  EXPECT_DOUBLE_EQ(s["mean_mm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(s["p95_mm"].get<double>(), 19.0);
  EXPECT_DOUBLE_EQ(s["max_mm"].get<double>(), 19.0);
  EXPECT_EQ(s["missed"], 1);
  EXPECT_EQ(s["targets"], 20);
}

TEST(AccuracyTest, StoppingEndsItWithTheResultsSoFar) {
  AccuracyTest test(two_targets(), 0);
  test.stop();
  EXPECT_TRUE(test.done());
  EXPECT_FALSE(test.advance(10 * kS));
  EXPECT_TRUE(test.results().empty());
}

TEST(CalibrationProgress, TheToolsProgressLinesAreRead) {
  auto p = parse_calibration_progress("[ 12.3 s]  42% decoding camera 2");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->percent, 42);
  EXPECT_EQ(p->step, "decoding camera 2");
  p = parse_calibration_progress("[100.0 s] 100% done   ");
  ASSERT_TRUE(p);
  EXPECT_EQ(p->step, "done");
  EXPECT_FALSE(parse_calibration_progress("calibration into /x failed"));
  EXPECT_FALSE(parse_calibration_progress(""));
}

}  // namespace
}  // namespace touchshell::app
