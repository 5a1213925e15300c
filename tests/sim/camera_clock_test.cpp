// When sim cameras capture and deliver (camera_clock.h), and the sim cameras keeping to it.
#include "touchshell/sim/camera_clock.h"

#include <gtest/gtest.h>

#include "test_support.h"
#include "touchshell/sim/rig.h"

namespace touchshell::sim {
namespace {

constexpr Nanoseconds kMs = 1'000'000;

TEST(SimCameraClock, CamerasInStepByDefault) {
  const SimCameraClock first({}, 0, 4, 60, 1, false), last({}, 3, 4, 60, 1, false);
  for (uint64_t n : {0ull, 1ull, 599ull}) {
    EXPECT_EQ(first.capture(n, 5 * kMs), 5 * kMs + static_cast<Nanoseconds>(n) * period_of(60));
    EXPECT_EQ(last.capture(n, 5 * kMs), first.capture(n, 5 * kMs));
    EXPECT_EQ(last.arrival(n, 5 * kMs), last.capture(n, 5 * kMs));
  }
}

TEST(SimCameraClock, FreeRunningCamerasHaveTheirPhaseRateAndDelivery) {
  SimCameraTiming t;
  t.phase_spread_ms = 3;
  t.drift_ppm = 100;
  t.delivery_skew_ms = 6;
  const SimCameraClock first(t, 0, 4, 60, 1, false), second(t, 1, 4, 60, 1, false), last(t, 3, 4, 60, 1, false);
  EXPECT_EQ(second.capture(0, 0), 1 * kMs);
  EXPECT_EQ(last.capture(0, 0), 3 * kMs);
  EXPECT_EQ(last.arrival(0, 0) - last.capture(0, 0), 6 * kMs);
  EXPECT_EQ(first.arrival(0, 0), first.capture(0, 0));
  // The first's frame period is 100 ppm short, the last's 100 ppm long: after 600 frames
  // (10 s), 1 ms off each way.
  EXPECT_NEAR(static_cast<double>(first.capture(600, 0) - 600 * period_of(60)), -1e6, 1e3);
  EXPECT_NEAR(static_cast<double>(last.capture(600, 0) - 3 * kMs - 600 * period_of(60)), 1e6, 1e3);
}

TEST(SimCameraClock, TriggeredCamerasExposeWithinTheirJitterOfThePulse) {
  SimCameraTiming t;
  t.trigger_jitter_us = 20;
  t.delivery_jitter_ms = 1;
  Nanoseconds widest = 0, latest = 0;
  for (size_t c = 0; c < 4; ++c) {
    const SimCameraClock clock(t, c, 4, 60, 7, true);
    for (uint64_t n = 0; n < 200; ++n) {
      const Nanoseconds off = clock.capture(n, 0) - static_cast<Nanoseconds>(n) * period_of(60);
      widest = std::max(widest, std::abs(off));
      latest = std::max(latest, clock.arrival(n, 0) - clock.capture(n, 0));
    }
  }
  EXPECT_LE(widest, 20'000);
  EXPECT_GT(widest, 15'000);  // the jitter is there
  EXPECT_LE(latest, 1 * kMs);
  EXPECT_GT(latest, kMs / 2);
}

TEST(SimCameraClock, TheSimCamerasCaptureAndDeliverByIt) {
  auto board = load_board(testing::source_dir() / "board" / "sim" / "board.json");
  ASSERT_TRUE(board) << board.error().message;
  board->sim->camera_timing.phase_spread_ms = 3;
  board->sim->camera_timing.delivery_skew_ms = 6;
  SteppedClock clock;
  auto rig = Rig::create(*board, clock);
  ASSERT_TRUE(rig) << rig.error().message;
  CameraSource& first = (*rig)->camera(0);
  CameraSource& last = (*rig)->camera(3);
  ASSERT_TRUE(first.start());
  ASSERT_TRUE(last.start());
  auto a = first.next_frame();
  ASSERT_TRUE(a);
  const Nanoseconds t0 = a->timestamp;
  EXPECT_EQ(clock.now(), t0);  // camera 0 delivers at once
  auto b = last.next_frame();
  ASSERT_TRUE(b);
  EXPECT_EQ(b->timestamp, t0 + 3 * kMs);
  EXPECT_EQ(clock.now(), t0 + 9 * kMs);  // captured 3 ms later, delivered 6 ms after that
  EXPECT_EQ(b->sequence, 0u);
}

TEST(SimTrigger, TriggeredSimCamerasExposeOnItsPulsesAndWaitWithoutThem) {
  auto board = load_board(testing::source_dir() / "board" / "sim" / "board.json");
  ASSERT_TRUE(board) << board.error().message;
  for (auto& c : board->cameras) c.external_trigger = true;
  board->camera_trigger = CameraTriggerConfig{};
  board->sim->camera_timing.trigger_jitter_us = 20;
  board->sim->camera_timing.delivery_skew_ms = 6;
  SteppedClock clock(1'000'000'000);
  auto rig = Rig::create(*board, clock);
  ASSERT_TRUE(rig) << rig.error().message;
  CameraTrigger* trigger = (*rig)->camera_trigger();
  ASSERT_NE(trigger, nullptr);
  EXPECT_FALSE(trigger->running());
  CameraSource& first = (*rig)->camera(0);
  CameraSource& last = (*rig)->camera(3);
  ASSERT_TRUE(first.start());
  ASSERT_TRUE(last.start());
  // No pulse: it waits as a real camera does, then says why.
  auto none = first.next_frame();
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("camera cam0: triggered externally, and camera_trigger is not pulsing"), std::string::npos)
      << none.error().message;

  ASSERT_TRUE(trigger->start(60, 100'000));
  EXPECT_TRUE(trigger->running());
  const Nanoseconds period = period_of(60);
  auto a = first.next_frame();
  auto b = last.next_frame();
  ASSERT_TRUE(a && b);
  // One pulse (a frame boundary after the start), each sensor within its jitter of it.
  const Nanoseconds pulse = (a->timestamp + period / 2) / period * period;
  EXPECT_GE(pulse, 1'250'000'000) << "the first pulse after the start, which came after the 250 ms wait";
  EXPECT_LE(std::abs(a->timestamp - pulse), 20'000);
  EXPECT_LE(std::abs(b->timestamp - pulse), 20'000);
  EXPECT_EQ(clock.now(), b->timestamp + 6 * kMs);  // the last delivers 6 ms after
  auto a2 = first.next_frame();
  ASSERT_TRUE(a2);
  EXPECT_LE(std::abs(a2->timestamp - (pulse + period)), 20'000) << "the next pulse";
  EXPECT_EQ(a2->sequence, a->sequence + 1);

  trigger->stop();
  EXPECT_FALSE(first.next_frame()) << "no pulse, no frame";
  EXPECT_FALSE(trigger->start(60, period)) << "a pulse as long as the period";
}

}  // namespace
}  // namespace touchshell::sim
