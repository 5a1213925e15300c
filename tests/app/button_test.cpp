// The recalibrate button: bounces ignored, short presses ignored, a held press fires once.
#include "touchshell/app/button.h"

#include <gtest/gtest.h>

namespace touchshell::app {
namespace {

constexpr Nanoseconds kMs = 1'000'000;

// Feeds a level every millisecond from `from` to `to`; the times at which it fired.
std::vector<Nanoseconds> feed(LongPressButton& b, bool level, Nanoseconds from, Nanoseconds to) {
  std::vector<Nanoseconds> fired;
  for (Nanoseconds t = from; t < to; t += kMs) {
    if (b.sample(level, t)) fired.push_back(t);
  }
  return fired;
}

TEST(LongPressButton, AHeldPressFiresOnceAfterTwoSeconds) {
  LongPressButton b;
  EXPECT_TRUE(feed(b, false, 0, 100 * kMs).empty());
  const auto fired = feed(b, true, 100 * kMs, 3000 * kMs);
  ASSERT_EQ(fired.size(), 1u);  // once, however long it is held
  EXPECT_EQ(fired[0], 2100 * kMs);  // 2 s after the press began
  EXPECT_TRUE(feed(b, false, 3000 * kMs, 3100 * kMs).empty());
  EXPECT_EQ(feed(b, true, 3100 * kMs, 5200 * kMs).size(), 1u);  // released and pressed again: again
}

TEST(LongPressButton, ShortPressesAndBouncesDoNothing) {
  LongPressButton b;
  EXPECT_TRUE(feed(b, true, 0, 1500 * kMs).empty());  // 1.5 s: too short
  EXPECT_TRUE(feed(b, false, 1500 * kMs, 1600 * kMs).empty());
  // Contact bounce: the level flips every 5 ms for a second, never holding 30 ms.
  for (Nanoseconds t = 1600 * kMs; t < 4000 * kMs; t += kMs) EXPECT_FALSE(b.sample((t / (5 * kMs)) % 2 == 0, t));
  EXPECT_FALSE(b.pressed());
}

TEST(LongPressButton, ABounceWhileHeldDoesNotRestartThePress) {
  LongPressButton b;
  feed(b, false, 0, 10 * kMs);
  auto fired = feed(b, true, 10 * kMs, 1000 * kMs);
  fired = feed(b, false, 1000 * kMs, 1010 * kMs);  // a 10 ms drop: shorter than the debounce
  EXPECT_TRUE(fired.empty());
  fired = feed(b, true, 1010 * kMs, 2100 * kMs);
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], 2010 * kMs);  // counted from the first press
}

}  // namespace
}  // namespace touchshell::app

namespace touchshell::app {
namespace {

TEST(LongPressButton, EdgeEventsWithKernelTimesFireAtTwoSecondsAfterTheBouncesSettle) {
  LongPressButton b;
  // A press with three bounces in its first 6 ms, read by the main loop 33 ms later, then
  // held: the kernel's times decide, not when the loop read them.
  const std::vector<GpioEdge> press{{1000 * kMs, true}, {1002 * kMs, false}, {1004 * kMs, true}, {1006 * kMs, false}, {1008 * kMs, true}};
  EXPECT_FALSE(b.edges(press, 1041 * kMs));
  EXPECT_TRUE(b.pressed());
  EXPECT_FALSE(b.edges({}, 3000 * kMs));
  EXPECT_TRUE(b.edges({}, 3008 * kMs)) << "2 s after the last bounce's edge";
  EXPECT_FALSE(b.edges({}, 4000 * kMs)) << "once per press";
  // Released and pressed again, both between two reads of the loop: a short press, nothing.
  const std::vector<GpioEdge> tap{{4100 * kMs, false}, {4200 * kMs, true}, {4300 * kMs, false}};
  EXPECT_FALSE(b.edges(tap, 4333 * kMs));
  EXPECT_FALSE(b.edges({}, 9000 * kMs));
  EXPECT_FALSE(b.pressed());
}

}  // namespace
}  // namespace touchshell::app
