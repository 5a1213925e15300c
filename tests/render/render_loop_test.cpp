// The one render loop: draw, a pluggable present, pacing at the refresh rate, late frames
// counted; on the calling thread with a stepped clock, and on its own thread in real time.
#include "touchshell/render/render_loop.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "touchshell/core/latest.h"
#include "touchshell/devices/clock.h"

namespace touchshell::render {
namespace {

VirtualProjector small_projector() {
  VirtualProjector v;
  v.model = CameraModel({160, 90}, {150, 150, 80, 45}, {});
  return v;
}

TEST(RenderLoop, PresentsEveryFrameAtItsRefreshAndCountsLateOnes) {
  auto context = GlContext::create_offscreen();
  ASSERT_TRUE(context) << context.error().message;
  auto renderer = ProjectorRenderer::create(small_projector());
  ASSERT_TRUE(renderer);
  SteppedClock clock;
  std::vector<Nanoseconds> presented_at;
  std::vector<double> brightness;
  Nanoseconds draw_cost = 0;
  RenderLoop loop(
      60,
      [&](ProjectorRenderer& r, const FrameInfo& f) -> Status {
        clock.advance(draw_cost);  // the time drawing takes
        const double v = static_cast<double>(f.index % 4) * 60;
        return r.clear(cv::Scalar(v, v, v));
      },
      present_by_readback([&](const cv::Mat& image) -> Status {
        presented_at.push_back(clock.now());
        brightness.push_back(cv::mean(image)[0]);
        return Status{};
      }),
      {[&] { return clock.now(); }, [&](Nanoseconds t) { clock.sleep_until(t); }});
  ASSERT_TRUE(loop.run(**renderer, 8));
  ASSERT_EQ(presented_at.size(), 8u);
  for (size_t k = 1; k < presented_at.size(); ++k) EXPECT_EQ(presented_at[k] - presented_at[k - 1], 16'666'667);
  EXPECT_NEAR(brightness[2], 120, 1);  // the frame drawn is the frame presented
  EXPECT_EQ(loop.counters().late, 0u);
  // Drawing that takes 1.5 refreshes: every frame late, and the loop keeps to the refresh
  // grid instead of drifting.
  draw_cost = 25'000'000;
  ASSERT_TRUE(loop.run(**renderer, 4));
  EXPECT_EQ(loop.counters().frames, 12u);
  EXPECT_EQ(loop.counters().late, 4u);
}

TEST(RenderLoop, RunsOnItsOwnThreadTakingTheNewestState) {
  Latest<int> state;  // what sensing would publish
  std::mutex m;
  std::vector<int> seen;
  SteadyClock clock;
  RenderLoop loop(
      60,
      [&](ProjectorRenderer& r, const FrameInfo&) -> Status {
        const auto s = state.get();
        std::lock_guard lock(m);
        seen.push_back(s ? *s : -1);
        return r.clear();
      },
      [](ProjectorRenderer&, const FrameInfo&) { return Status{}; }, {[&] { return clock.now(); }, [&](Nanoseconds t) { clock.sleep_until(t); }});
  ASSERT_TRUE(loop.start(small_projector()));
  for (int k = 1; k <= 10; ++k) {
    state.set(k);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Waits (without timing anything) until a frame has drawn the last state.
  auto saw_last = [&] {
    std::lock_guard lock(m);
    return !seen.empty() && seen.back() == 10;
  };
  for (int k = 0; k < 500 && !saw_last(); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  loop.stop();
  EXPECT_TRUE(loop.last_error().empty()) << loop.last_error();
  EXPECT_GE(loop.counters().frames, 2u);
  std::lock_guard lock(m);
  EXPECT_EQ(seen.back(), 10);
}

}  // namespace
}  // namespace touchshell::render
