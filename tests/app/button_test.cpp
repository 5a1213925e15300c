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
