// Tracking on made-up touches: IDs, phases, missed frames, drags, and the 1€ filter's
// trade of jitter at rest against lag at speed.
#include "touchshell/sense/tracking.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace touchshell::sense {
namespace {

constexpr Nanoseconds kFrame = 16'666'667;  // 60 Hz

Touch touch_at(double x, double y, double z = 300) {
  Touch t;
  t.gfx3 = Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  t.pro2 = Eigen::Vector2d(x * 6, y * 6);  // about 6 projector px a mm
  t.cameras = {0, 1};
  return t;
}

TEST(OneEuroFilter, SmoothsJitterAtRestAndFollowsAMovingPoint) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.3);  // mm
  OneEuroFilter f;
  double in_sq = 0, out_sq = 0;
  for (int k = 0; k < 600; ++k) {
    Eigen::Vector3d p(noise(rng), noise(rng), 0);
    Eigen::Vector2d q(0, 0);
    in_sq += p.squaredNorm();
    f.filter(p, q, k == 0 ? 0 : 1.0 / 60);
    if (k > 60) out_sq += p.squaredNorm();
  }
  // At rest the jitter falls to under half (measured: 0.15 of 0.42 mm).
  EXPECT_LT(std::sqrt(out_sq / 539), std::sqrt(in_sq / 600) / 2);

  // A drag at 200 mm/s: the filtered point trails by little, where a plain 1 Hz low-pass
  // (the filter's cutoff at rest) would trail by about v / (2 pi 1 Hz) = 32 mm.
  OneEuroFilter g;
  double lag = 0;
  for (int k = 0; k < 120; ++k) {
    const double x = 200.0 * k / 60;
    Eigen::Vector3d p(x, 0, 0);
    Eigen::Vector2d q(6 * x, 0);
    g.filter(p, q, k == 0 ? 0 : 1.0 / 60);
    lag = x - p.x();
    EXPECT_NEAR(q.x(), 6 * p.x(), 1e-9);  // the followed coordinates get the same smoothing
  }
  EXPECT_LT(lag, 5.0);
  EXPECT_GT(lag, 0.0);
  EXPECT_NEAR(g.velocity().x(), 200, 10);
}

TEST(TouchTracker, GivesDownMoveAndUpWithOneId) {
  TouchTracker tracker;
  auto e = tracker.update({touch_at(0, 0)}, 0);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].phase, TouchPhase::down);
  const uint32_t id = e[0].id;
  EXPECT_GT(id, 0u);
  for (int k = 1; k < 5; ++k) {
    e = tracker.update({touch_at(k, 0)}, k * kFrame);
    ASSERT_EQ(e.size(), 1u);
    EXPECT_EQ(e[0].phase, TouchPhase::move);
    EXPECT_EQ(e[0].id, id);
    EXPECT_EQ(e[0].timestamp, k * kFrame);
  }
  // One frame unseen: still alive, no event; the second ends it.
  e = tracker.update({}, 5 * kFrame);
  EXPECT_TRUE(e.empty());
  EXPECT_EQ(tracker.active().size(), 1u);
  e = tracker.update({}, 6 * kFrame);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].phase, TouchPhase::up);
  EXPECT_EQ(e[0].id, id);
  EXPECT_TRUE(tracker.active().empty());
  // A new touch is a new ID.
  e = tracker.update({touch_at(0, 0)}, 7 * kFrame);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_NE(e[0].id, id);
}

// The hover hysteresis: a finger that fades (lifting, or pressing less) stays down while
// fusion calls it weak (Touch::can_continue, above keep_peak_ratio), but a weak candidate
// alone never puts a touch down.
TEST(TouchTracker, AWeakCandidateKeepsATouchDownButStartsNone) {
  TouchTracker tracker;
  EXPECT_TRUE(tracker.update({}, 0, {touch_at(0, 0)}).empty()) << "a weak candidate put a touch down";
  EXPECT_TRUE(tracker.active().empty());
  const uint32_t id = tracker.update({touch_at(0, 0)}, kFrame)[0].id;
  for (int k = 2; k < 12; ++k) {
    const auto e = tracker.update({}, k * kFrame, {touch_at(0.5 * k, 0)});
    ASSERT_EQ(e.size(), 1u) << "frame " << k;
    EXPECT_EQ(e[0].phase, TouchPhase::move);
    EXPECT_EQ(e[0].id, id);
  }
  // Weak candidates far from it continue nothing: it goes up after its missed frames.
  EXPECT_TRUE(tracker.update({}, 12 * kFrame, {touch_at(200, 0)}).empty());
  const auto e = tracker.update({}, 13 * kFrame, {touch_at(200, 0)});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].phase, TouchPhase::up);
  EXPECT_EQ(e[0].id, id);
  EXPECT_TRUE(tracker.active().empty()) << "the far weak candidate started a track";
}

TEST(TouchTracker, AMissedFrameDoesNotSplitADrag) {
  TouchTracker tracker;
  uint32_t id = tracker.update({touch_at(0, 0)}, 0)[0].id;
  for (int k = 1; k < 30; ++k) {
    const bool missed = k % 7 == 0;  // one frame in seven lost
    const auto e = tracker.update(missed ? std::vector<Touch>{} : std::vector<Touch>{touch_at(3.0 * k, 0)}, k * kFrame);
    if (missed) {
      EXPECT_TRUE(e.empty());
      continue;
    }
    ASSERT_EQ(e.size(), 1u) << "frame " << k;
    EXPECT_EQ(e[0].id, id);
    EXPECT_EQ(e[0].phase, TouchPhase::move);
  }
}

TEST(TouchTracker, SetsThatLackTheCamerasThatSawATouchDoNotEndIt) {
  // Seen by cameras 0 and 1 (touch_at); fusion needs two cameras to see a touch.
  TouchTracker tracker;
  const uint32_t id = tracker.update({touch_at(0, 0)}, 0, {}, {0b1111, 2})[0].id;
  // Five sets with only camera 2 or cameras 1 and 2 in them (0 fell behind): they could not
  // have seen it, and it stays down.
  for (int k = 1; k <= 5; ++k) {
    EXPECT_TRUE(tracker.update({}, k * kFrame, {}, {k % 2 ? 0b0100u : 0b0110u, 2}).empty()) << "set " << k;
  }
  auto e = tracker.update({touch_at(1, 0)}, 6 * kFrame, {}, {0b1111, 2});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].phase, TouchPhase::move);
  EXPECT_EQ(e[0].id, id);
  // Sets that hold its cameras and do not see it end it as before: two.
  EXPECT_TRUE(tracker.update({}, 7 * kFrame, {}, {0b0011, 2}).empty());
  e = tracker.update({}, 8 * kFrame, {}, {0b1011, 2});
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].phase, TouchPhase::up);

  // Its camera gone for good while the finger is down: it ends after max_unseen_s.
  TouchTracker gone;
  gone.update({touch_at(0, 0)}, 0, {}, {0b1111, 2});
  int k = 1;
  for (; k < 60 && gone.update({}, k * kFrame, {}, {0b1110, 2}).empty(); ++k) {
  }
  EXPECT_EQ(k, 15) << "the first set more than 0.25 s after it was last seen (15 frames: 250.000005 ms)";
}

TEST(TouchTracker, FiveFingersDraggingSideBySideKeepTheirIds) {
  TouchTracker tracker;
  std::map<int, uint32_t> id_of_finger;
  for (int k = 0; k < 90; ++k) {
    // Five fingers 18 mm apart, dragging together at 300 mm/s along a curve.
    std::vector<Touch> touches;
    const double s = k / 60.0;
    for (int f = 0; f < 5; ++f) touches.push_back(touch_at(18.0 * f + 60 * std::sin(5 * s), 300 * s * 0.3 + 10 * f));
    // The order the fusion reports them in changes from frame to frame.
    std::rotate(touches.begin(), touches.begin() + k % 5, touches.end());
    const auto events = tracker.update(touches, k * kFrame);
    ASSERT_EQ(events.size(), 5u);
    for (const TouchEvent& e : events) {
      // Which finger: the nearest true position.
      int finger = -1;
      double best = 1e9;
      for (int f = 0; f < 5; ++f) {
        const double d = (e.gfx3 - touch_at(18.0 * f + 60 * std::sin(5 * s), 300 * s * 0.3 + 10 * f).gfx3).norm();
        if (d < best) best = d, finger = f;
      }
      if (k == 0) {
        EXPECT_EQ(e.phase, TouchPhase::down);
        id_of_finger[finger] = e.id;
      } else {
        EXPECT_EQ(e.phase, TouchPhase::move);
        EXPECT_EQ(e.id, id_of_finger[finger]) << "frame " << k << " finger " << finger;
      }
    }
  }
  EXPECT_EQ(id_of_finger.size(), 5u);
}

TEST(TouchTracker, ATouchBeyondTheGateIsANewTouch) {
  TouchTracker tracker;  // gate 12 mm
  const uint32_t a = tracker.update({touch_at(0, 0)}, 0)[0].id;
  const auto e = tracker.update({touch_at(40, 0)}, kFrame);
  // The old one is unseen (alive for one more frame), the far one is down.
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].phase, TouchPhase::down);
  EXPECT_NE(e[0].id, a);
  EXPECT_EQ(tracker.active().size(), 2u);
}

TEST(TrackerOptions, RefusesNonsense) {
  TrackerOptions o;
  EXPECT_TRUE(o.check());
  o.gate_mm = 0;
  EXPECT_FALSE(o.check());
  o = {};
  o.frames_to_up = 0;
  EXPECT_FALSE(o.check());
  o = {};
  o.max_unseen_s = 0;
  EXPECT_FALSE(o.check());
  o = {};
  o.smoothing.min_cutoff_hz = 0;
  EXPECT_FALSE(o.check());
}

}  // namespace
}  // namespace touchshell::sense
