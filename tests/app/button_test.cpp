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

namespace touchshell::app {
namespace {

constexpr Nanoseconds kGestureMs = 1'000'000;

// Feeds a level every millisecond from `from` to `to`; the actions and their times.
std::vector<std::pair<ButtonAction, Nanoseconds>> feed(ButtonGestures& g, bool level, Nanoseconds from, Nanoseconds to) {
  std::vector<std::pair<ButtonAction, Nanoseconds>> out;
  for (Nanoseconds t = from; t < to; t += kGestureMs) {
    if (const ButtonAction a = g.sample(level, t); a != ButtonAction::none) out.emplace_back(a, t);
  }
  return out;
}

using Actions = std::vector<std::pair<ButtonAction, Nanoseconds>>;

TEST(ButtonGestures, APressAfterTheStartIsALongPressAtTwoSecondsAsBefore) {
  ButtonGestures g;
  EXPECT_TRUE(feed(g, false, 0, 500 * kGestureMs).empty());
  EXPECT_EQ(feed(g, true, 500 * kGestureMs, 12000 * kGestureMs), (Actions{{ButtonAction::long_press, 2500 * kGestureMs}}));  // never a reset
  EXPECT_TRUE(feed(g, false, 12000 * kGestureMs, 12100 * kGestureMs).empty());
}

TEST(ButtonGestures, HeldThroughTheStartForTenSecondsIsAResetAndNothingElse) {
  ButtonGestures g;
  EXPECT_EQ(feed(g, true, 0, 15000 * kGestureMs), (Actions{{ButtonAction::reset, 10000 * kGestureMs}}));
  EXPECT_TRUE(feed(g, false, 15000 * kGestureMs, 15100 * kGestureMs).empty());  // letting go after: nothing more
  EXPECT_EQ(feed(g, true, 15100 * kGestureMs, 17200 * kGestureMs).size(), 1u);  // the next press is a long press again
}

TEST(ButtonGestures, HeldThroughTheStartAndLetGoEarlierIsALongPressAtTheRelease) {
  ButtonGestures g;
  EXPECT_TRUE(feed(g, true, 0, 4000 * kGestureMs).empty());  // past 2 s it waits: it may become a reset
  EXPECT_EQ(feed(g, false, 4000 * kGestureMs, 4100 * kGestureMs), (Actions{{ButtonAction::long_press, 4030 * kGestureMs}}));
  ButtonGestures short_one;
  EXPECT_TRUE(feed(short_one, true, 0, 1000 * kGestureMs).empty());
  EXPECT_TRUE(feed(short_one, false, 1000 * kGestureMs, 2000 * kGestureMs).empty());  // too short for anything
  ButtonGestures bounce;
  EXPECT_TRUE(feed(bounce, true, 0, 5 * kGestureMs).empty());  // a bounce at the start: not held
  EXPECT_TRUE(feed(bounce, false, 5 * kGestureMs, 100 * kGestureMs).empty());
  EXPECT_EQ(feed(bounce, true, 100 * kGestureMs, 2200 * kGestureMs), (Actions{{ButtonAction::long_press, 2100 * kGestureMs}}));  // a later press acts at 2 s
}

TEST(ButtonGestures, EdgeEventsAfterTheStartingLevel) {
  ButtonGestures g;
  EXPECT_EQ(g.sample(true, 0), ButtonAction::none);  // the level read once when the line opened
  const std::vector<GpioEdge> none;
  EXPECT_EQ(g.edges(none, 5000 * kGestureMs), ButtonAction::none);
  EXPECT_EQ(g.edges(none, 10000 * kGestureMs), ButtonAction::reset);
  ButtonGestures later;
  EXPECT_EQ(later.sample(false, 0), ButtonAction::none);
  const std::vector<GpioEdge> press{{1000 * kGestureMs, true}};
  EXPECT_EQ(later.edges(press, 1100 * kGestureMs), ButtonAction::none);
  EXPECT_EQ(later.edges(none, 3000 * kGestureMs), ButtonAction::long_press);
  EXPECT_STREQ(to_string(ButtonAction::reset), "reset");
}

}  // namespace
}  // namespace touchshell::app
