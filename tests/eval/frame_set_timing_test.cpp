// How far apart the frames of a set are, by capture time and by arrival, for the sim
// cameras' timings (frame_set_timing.h). The replay is exact arithmetic, so the bounds sit
// just above what it gives today (README quotes these figures, with `touchshell bench sense`).
#include "touchshell/eval/frame_set_timing.h"

#include <gtest/gtest.h>

namespace touchshell::eval {
namespace {

SimCameraTiming three_ms_delivery_skew() {
  SimCameraTiming t;
  t.delivery_skew_ms = 3;
  t.delivery_jitter_ms = 1;
  return t;
}

TEST(FrameSetTiming, FreeRunningCamerasStartedTogetherMakeSetsWithinAMillisecond) {
  SimCameraTiming t = three_ms_delivery_skew();
  t.phase_spread_ms = 0.5;
  t.drift_ppm = 20;
  const FrameSetTiming r = measure_frame_set_timing(t, {});
  EXPECT_EQ(r.by_capture_time.samples, 600u);
  // Measured: median 0.70 ms, max 0.90 ms (the phases, drifting 0.4 ms apart in 10 s).
  EXPECT_LE(r.by_capture_time.p50_ms, 0.75);
  EXPECT_LE(r.by_capture_time.max_ms, 0.95);
  EXPECT_EQ(r.sets_missing_a_camera, 0u);
  EXPECT_EQ(r.frames_dropped_by_capture_time, 0u);
}

TEST(FrameSetTiming, ByCaptureTimeBeatsArrivalWhenThePhasesAreApart) {
  SimCameraTiming t = three_ms_delivery_skew();
  t.phase_spread_ms = 12;
  t.drift_ppm = 20;
  const FrameSetTiming r = measure_frame_set_timing(t, {});
  // Measured: 8.0 ms by capture time (a camera more than half a frame off sits a set out),
  // 12.2 ms by arrival. Only a trigger brings such cameras together.
  EXPECT_LT(r.by_capture_time.p50_ms, r.by_arrival.p50_ms - 3.0);
  EXPECT_LE(r.by_capture_time.p50_ms, 8.5);
  EXPECT_GT(r.by_arrival.p50_ms, 12.0);
}

TEST(FrameSetTiming, TriggeredCamerasMakeSetsWithinATenthOfAMillisecond) {
  SimCameraTiming t = three_ms_delivery_skew();
  t.trigger_jitter_us = 20;
  FrameSetTimingOptions o;
  o.triggered = true;
  const FrameSetTiming r = measure_frame_set_timing(t, o);
  // Measured: median 0.025 ms, max 0.039 ms (two sensors' jitter of +-20 us).
  EXPECT_LE(r.by_capture_time.p50_ms, 0.04);
  EXPECT_LE(r.by_capture_time.max_ms, 0.04);
  EXPECT_EQ(r.sets_missing_a_camera, 0u);
}

}  // namespace
}  // namespace touchshell::eval
