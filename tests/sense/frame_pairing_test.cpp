// Frame sets by capture time (frame_pairing.h), with constructed timestamps.
#include "touchshell/sense/frame_pairing.h"
#include "touchshell/sense/pipeline.h"

#include <gtest/gtest.h>

namespace touchshell::sense {
namespace {

constexpr Nanoseconds kMs = 1'000'000;
constexpr Nanoseconds kFrame = 16'666'667;

TEST(PairFrames, NothingUntilEveryCameraHasAFrame) {
  EXPECT_FALSE(pair_frames({}, 8 * kMs));
  EXPECT_FALSE(pair_frames({{0}, {}}, 8 * kMs));
}

TEST(PairFrames, TheSetsTimeIsTheLaggardsNewestAndEachCameraGivesItsNearest) {
  // Camera 1 is a frame behind in delivery; camera 2 captures 3 ms after camera 0.
  const std::vector<std::vector<Nanoseconds>> waiting = {{0, kFrame}, {1 * kMs}, {3 * kMs, kFrame + 3 * kMs}};
  const auto p = pair_frames(waiting, 8 * kMs);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->set_time, 1 * kMs);
  EXPECT_EQ(p->chosen, (std::vector<std::optional<size_t>>{0, 0, 0}));
  EXPECT_EQ(p->stale, (std::vector<size_t>{0, 0, 0}));
  EXPECT_EQ(p->spread, 3 * kMs);
  // What the newest frames would have made.
  EXPECT_EQ(newest_frames_spread(waiting), kFrame + 3 * kMs - 1 * kMs);
}

TEST(PairFrames, FramesOlderThanTheChosenOneAreStale) {
  const auto p = pair_frames({{0, kFrame, 2 * kFrame}, {2 * kFrame + kMs}}, 8 * kMs);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->set_time, 2 * kFrame);
  EXPECT_EQ(p->chosen[0], 2u);
  EXPECT_EQ(p->stale[0], 2u);
  EXPECT_EQ(p->chosen[1], 0u);
  EXPECT_EQ(p->spread, kMs);
}

TEST(PairFrames, ACameraWithNoFrameNearEnoughSitsTheSetOutAndKeepsItsLaterFrames) {
  // Camera 1 dropped the frame near 0: its frames are a frame early and a frame late.
  const auto p = pair_frames({{0}, {-kFrame, kFrame}}, 8 * kMs);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->set_time, 0);
  EXPECT_EQ(p->chosen[0], 0u);
  EXPECT_FALSE(p->chosen[1]);
  EXPECT_EQ(p->stale[1], 1u);  // the early one goes, the late one waits
  EXPECT_EQ(p->spread, 0);
}

struct Stamp {
  Nanoseconds timestamp;
};

TEST(FrameSetQueues, AFullQueueDropsItsOldestAndASetTakesTheNearestFrames) {
  FrameSetQueues<Stamp> q(2, 8 * kMs);
  uint64_t dropped = 0;
  for (int n = 0; n < 5; ++n) dropped += q.push(0, {n * kFrame});
  EXPECT_EQ(dropped, 1u);  // four wait
  EXPECT_FALSE(q.all_have_frames());
  q.push(1, {2 * kFrame + kMs});
  const auto set = q.take_set();
  ASSERT_TRUE(set.whole());
  EXPECT_EQ(set.frames[0]->timestamp, 2 * kFrame);
  EXPECT_EQ(set.dropped, 1u);  // camera 0's frame at 1 frame: older than the set
  EXPECT_EQ(set.spread, kMs);
  EXPECT_TRUE(q.has_frame(0));  // its later frames wait
  EXPECT_FALSE(q.has_frame(1));
}

TEST(FrameSetQueues, AFrameThatComesAfterItsSetWasMadeWithoutItIsDropped) {
  FrameSetQueues<Stamp> q(2, 8 * kMs);
  q.push(0, {0});
  const auto without = q.take_set();  // camera 1 given up on
  EXPECT_FALSE(without.whole());
  q.push(1, {kMs});        // captured for that set: late
  q.push(1, {kFrame});     // the next one is not
  EXPECT_EQ(q.drop_late(), 1u);
  q.push(0, {kFrame});
  const auto next = q.take_set();
  ASSERT_TRUE(next.whole());
  EXPECT_EQ(next.spread, 0);
  EXPECT_TRUE(q.empty());
}

TEST(FrameSetQueues, ACameraFallenFurtherBehindThanTheOthersKeepSitsOutInsteadOfMakingASetAlone) {
  // Camera 0's capture thread was starved: its newest frame is at 0, while cameras 1 and 2
  // kept only their four newest, the first a frame later. A set at 0 would be camera 0's
  // alone, and a touch that takes two cameras to see would go unseen.
  FrameSetQueues<Stamp> q(3, 8 * kMs);
  q.push(0, {0});
  for (int n = 0; n <= 4; ++n) {
    q.push(1, {n * kFrame});
    q.push(2, {n * kFrame});
  }
  const auto set = q.take_set();
  EXPECT_FALSE(set.frames[0]);
  ASSERT_TRUE(set.frames[1] && set.frames[2]);
  EXPECT_EQ(set.set_time, 4 * kFrame);  // the newest, as for any set
  EXPECT_EQ(set.dropped, 1u + 3u + 3u);  // camera 0's, and the others' older than the set
  EXPECT_TRUE(q.empty());

  // One frame behind, it still sets the time: the others have its frame.
  FrameSetQueues<Stamp> behind(3, 8 * kMs);
  behind.push(0, {kFrame});
  for (int n = 1; n <= 4; ++n) {
    behind.push(1, {n * kFrame});
    behind.push(2, {n * kFrame});
  }
  const auto whole = behind.take_set();
  ASSERT_TRUE(whole.whole());
  EXPECT_EQ(whole.set_time, kFrame);
  EXPECT_EQ(whole.dropped, 0u);

  // Two fallen behind together make their set: neither is alone.
  FrameSetQueues<Stamp> two(3, 8 * kMs);
  two.push(0, {0});
  two.push(1, {0});
  for (int n = 1; n <= 4; ++n) two.push(2, {n * kFrame});
  const auto pair = two.take_set();
  EXPECT_TRUE(pair.frames[0] && pair.frames[1]);
  EXPECT_FALSE(pair.frames[2]);
}

TEST(PairingTolerance, HalfTheSlowestCamerasFramePeriod) {
  EXPECT_EQ(pairing_tolerance({60, 30, 90}), 16'666'667);
  EXPECT_EQ(pairing_tolerance({60}), 8'333'333);
  EXPECT_EQ(pairing_tolerance({}), SensingPipeline::kDefaultPairingTolerance);
}

}  // namespace
}  // namespace touchshell::sense
