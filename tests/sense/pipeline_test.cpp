// The engine (one thread) and the pipeline (capture and fusion threads, the bus, latency)
// on the default sim rig with its true lookup table.
#include "touchshell/sense/pipeline.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <functional>

#include "sim_bench.h"

namespace touchshell::sense {
namespace {

using testing_rig::bench;
using testing_rig::fingers;

constexpr Nanoseconds kFrame = 16'666'667;

std::vector<cv::Mat> frame_set(Nanoseconds t, uint64_t sequence) {
  std::vector<cv::Mat> frames;
  for (size_t c = 0; c < bench().rig->camera_count(); ++c) frames.push_back(bench().rig->render(c, t, sequence));
  return frames;
}

std::vector<std::vector<cv::Mat>> background_frames() {
  EXPECT_TRUE(bench().rig->set_scenario(sim::Scenario{}, 0));
  std::vector<std::vector<cv::Mat>> per_camera(bench().rig->camera_count());
  for (uint64_t k = 0; k < 6; ++k) {
    const auto set = frame_set(0, 500 + k);
    for (size_t c = 0; c < set.size(); ++c) per_camera[c].push_back(set[c]);
  }
  return per_camera;
}

TEST(SensingEngine, TracksAFingerFromDownThroughADragToUp) {
  auto engine = SensingEngine::create(bench().lut, {});
  ASSERT_TRUE(engine) << engine.error().message;
  EXPECT_FALSE(engine->process(frame_set(0, 1), 0)) << "no background yet";
  ASSERT_TRUE(engine->learn_background(background_frames()));
  // A finger lands on the left cheek, drags to the nose tip over half a second, and lifts.
  sim::Scenario s;
  s.actors.push_back({"finger", sim::ActorKind::finger, false,
                      {{0.0, sim::SpotTarget{"left_cheek"}, 0.0}, {0.5, sim::SpotTarget{"nose_tip"}, 0.0}, {0.6, std::nullopt, std::nullopt}}});
  ASSERT_TRUE(bench().rig->set_scenario(s, 0));
  std::vector<uint32_t> ids;
  int downs = 0, ups = 0;
  for (int k = 0; k < 45; ++k) {
    const Nanoseconds t = k * kFrame;
    auto r = engine->process(frame_set(t, static_cast<uint64_t>(k)), t);
    ASSERT_TRUE(r) << r.error().message;
    for (const TouchEvent& e : r->events) {
      ids.push_back(e.id);
      downs += e.phase == TouchPhase::down;
      ups += e.phase == TouchPhase::up;
      if (e.phase == TouchPhase::move && t < 500'000'000) {
        const auto truth = bench().rig->truth().actors_at(t);
        ASSERT_EQ(truth.size(), 1u);
        // Smoothed, and the finger moves about 1.6 mm a frame: the 1€ filter trails little.
        EXPECT_LT((e.gfx3.cast<double>() - truth[0].contact_gfx3).norm(), 3.0) << "frame " << k;
      }
    }
  }
  EXPECT_EQ(downs, 1);
  EXPECT_EQ(ups, 1);
  ASSERT_FALSE(ids.empty());
  EXPECT_TRUE(std::all_of(ids.begin(), ids.end(), [&](uint32_t id) { return id == ids.front(); })) << "one ID for the whole drag";
}

TEST(SensingEngine, RefusesFramesThatDoNotMatchTheTable) {
  auto engine = SensingEngine::create(bench().lut, {});
  ASSERT_TRUE(engine);
  auto bg = background_frames();
  bg.pop_back();
  const Status s = engine->learn_background(bg);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("background frames for 3 cameras; the lookup table has 4"), std::string::npos) << s.error().message;
  EXPECT_FALSE(engine->has_background());  // nothing half-learnt
  std::vector<std::vector<cv::Mat>> small(4, std::vector<cv::Mat>(3, cv::Mat(240, 320, CV_8UC1, cv::Scalar(20))));
  const Status t = engine->learn_background(small);
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().message.find("camera 0: frames are 320x240"), std::string::npos) << t.error().message;
}

TEST(SensingOptions, ReadFromSettingsWithClearErrors) {
  auto o = sensing_options_from_json(nlohmann::json::parse(R"({"fusion": {"min_confidence": 1.2, "agreement_weights": [0.1, 0.5, 1]},
                                                                "tracking": {"gate_mm": 20, "max_unseen_s": 0.5}, "background": {"frames": 12}})"),
                                     "board.sensing");
  ASSERT_TRUE(o) << o.error().message;
  EXPECT_EQ(o->fusion.min_confidence, 1.2);
  EXPECT_EQ(o->fusion.agreement_weight[2], 0.5);
  EXPECT_EQ(o->fusion.agreement_weight[4], 1.0);  // the last weight repeats
  EXPECT_EQ(o->tracking.gate_mm, 20);
  EXPECT_EQ(o->tracking.max_unseen_s, 0.5);
  EXPECT_EQ(o->background_frames, 12);
  EXPECT_EQ(o->blobs.max_area_px, BlobOptions{}.max_area_px);  // the rest keeps its defaults

  auto bad_key = sensing_options_from_json(nlohmann::json::parse(R"({"fusion": {"min_confidenc": 1}})"), "board.sensing");
  ASSERT_FALSE(bad_key);
  EXPECT_EQ(bad_key.error().message, "board.sensing.fusion.min_confidenc: unknown setting (see docs/sensing.md)");
  auto out_of_range = sensing_options_from_json(nlohmann::json::parse(R"({"tracking": {"frames_to_up": 0}})"), "board.sensing");
  ASSERT_FALSE(out_of_range);
  EXPECT_EQ(out_of_range.error().message, "board.sensing.tracking.frames_to_up: 0 is out of range (1 to 1000)");
  auto not_whole = sensing_options_from_json(nlohmann::json::parse(R"({"grid_scale": 2.5})"), "s");
  ASSERT_FALSE(not_whole);
  EXPECT_EQ(not_whole.error().message, "s.grid_scale: expected a whole number");
}

TEST(LatencyStats, MedianAndTail) {
  std::vector<double> v;
  for (int k = 1; k <= 100; ++k) v.push_back(k);
  const LatencyStats s = latency_stats(v);
  EXPECT_EQ(s.samples, 100u);
  EXPECT_NEAR(s.p50_ms, 50.5, 0.6);
  EXPECT_NEAR(s.p99_ms, 99, 1.0);
  EXPECT_EQ(s.max_ms, 100);
  EXPECT_EQ(latency_stats({}).samples, 0u);
}

// Polls until done() holds, or gives up after two minutes so that a broken pipeline fails
// rather than hangs. It returns as soon as done() holds: the long limit costs nothing when
// things work, and under qemu one frame set takes a second or more.
[[nodiscard]] bool wait_for(const std::function<bool()>& done) {
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::minutes(2);
  while (!done()) {
    if (std::chrono::steady_clock::now() > give_up) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

[[nodiscard]] bool wait_until_idle(const SensingPipeline& pipeline) {
  return wait_for([&] { return pipeline.idle(); });
}

// Every camera's frame in `frames` (an empty one is not pushed: that camera is silent),
// stamped `age` before now.
void push_frames(SensingPipeline& pipeline, const Clock& clock, const std::vector<cv::Mat>& frames,
                 Nanoseconds age = 0) {
  const Nanoseconds stamp = clock.now() - age;
  for (size_t c = 0; c < frames.size(); ++c) {
    if (!frames[c].empty()) pipeline.push(static_cast<int>(c), {frames[c], stamp});
  }
}

// Sets with no touch until the background is learnt (four, unless one was replaced before
// the fusion thread took it).
void learn_background(SensingPipeline& pipeline, const Clock& clock) {
  ASSERT_TRUE(bench().rig->set_scenario(sim::Scenario{}, 0));
  std::vector<std::vector<cv::Mat>> empty;
  for (uint64_t k = 0; k < 4; ++k) empty.push_back(frame_set(0, 800 + k));
  for (int k = 0; k < 40 && pipeline.learning_background(); ++k) {
    push_frames(pipeline, clock, empty[static_cast<size_t>(k) % empty.size()]);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(wait_for([&] { return !pipeline.learning_background(); }));
}

// A started pipeline on the sim rig's table, collecting what it publishes, its background
// learnt from sets with no touch. Its clock moves only when the test moves it, so how long
// a camera has been silent is the test's to say, however long a frame set takes to sense:
// under qemu, seconds, and on the real clock every camera would seem silent by the next set.
struct LearntPipeline {
  SteppedClock clock;
  std::mutex m;
  std::vector<FrameSetResult> results;
  std::unique_ptr<SensingPipeline> pipeline;
};

void start_learnt(LearntPipeline& p) {
  SensingOptions options;
  options.background_frames = 4;
  auto engine = SensingEngine::create(bench().lut, options);
  ASSERT_TRUE(engine);
  p.pipeline = std::make_unique<SensingPipeline>(std::move(*engine), [&p] { return p.clock.now(); });
  p.pipeline->bus().subscribe([&p](const FrameSetResult& r) {
    std::lock_guard lock(p.m);
    p.results.push_back(r);
  });
  ASSERT_TRUE(p.pipeline->start({}));
  ASSERT_NO_FATAL_FAILURE(learn_background(*p.pipeline, p.clock));
  ASSERT_FALSE(p.pipeline->learning_background()) << p.pipeline->last_error();
}

TEST(SensingPipeline, LearnsTheBackgroundThenPublishesTouchesWithTheirLatency) {
  LearntPipeline p;
  ASSERT_NO_FATAL_FAILURE(start_learnt(p));
  SensingPipeline& pipeline = *p.pipeline;
  auto& m = p.m;
  auto& results = p.results;
  // Each set is captured 5 ms before it is pushed, a frame after the last.
  constexpr Nanoseconds kCaptureAge = 5'000'000;
  auto push_set = [&](const std::vector<cv::Mat>& frames) {
    p.clock.advance(kFrame);
    push_frames(pipeline, p.clock, frames, kCaptureAge);
  };
  // A set pushed while the background was being learnt is sensed as an ordinary set.
  ASSERT_TRUE(wait_until_idle(pipeline));
  const uint64_t after_learning = pipeline.counters().frame_sets;
  {
    std::lock_guard lock(m);
    results.clear();
  }
  // Then a finger on the chin.
  const auto scenario = fingers({{"chin", 0.0}});
  ASSERT_TRUE(bench().rig->set_scenario(scenario, 0));
  for (uint64_t k = 0; k < 3; ++k) {
    push_set(frame_set(100'000'000, 900 + k));
    ASSERT_TRUE(wait_until_idle(pipeline));
    EXPECT_EQ(pipeline.counters().frame_sets, after_learning + k + 1);
  }
  pipeline.stop();
  std::lock_guard lock(m);
  ASSERT_EQ(results.size(), 3u) << pipeline.last_error();
  ASSERT_EQ(results[0].events.size(), 1u) << results[0].fusion.touches.size() << " touches, " << results[0].fusion.rejected.size() << " rejected, after " << after_learning << (results[0].fusion.rejected.empty() ? std::string() : fmt::format(" (confidence {}, peak ratio {}, disparity {})", results[0].fusion.rejected[0].confidence, results[0].fusion.rejected[0].peak_ratio, results[0].fusion.rejected[0].disparity_mm));
  EXPECT_EQ(results[0].events[0].phase, TouchPhase::down);
  EXPECT_EQ(results[2].active.size(), 1u);
  // From each set's capture to its event, on the pipeline's clock (the sets left queued
  // from the learning were stamped when pushed: 0 ms; they are fewer than the queue's depth).
  const LatencyStats latency = pipeline.latency();
  EXPECT_EQ(latency.samples, after_learning + 3);
  EXPECT_DOUBLE_EQ(latency.p99_ms, 5.0);
  EXPECT_DOUBLE_EQ(latency.max_ms, 5.0);
  EXPECT_DOUBLE_EQ(pipeline.set_spread().max_ms, 0.0);  // every set's frames share a time
  EXPECT_EQ(pipeline.counters().processing_errors, 0u);
}

// Cameras that drop frames unevenly: at each frame time one camera, a different one each
// time, has none, so no set is ever whole. Each camera's frames still count towards the
// background (a recording made on a busy machine looks like this).
TEST(SensingPipeline, LearnsTheBackgroundWhenNoSetIsWhole) {
  SteppedClock clock;
  SensingOptions options;
  options.background_frames = 4;
  auto engine = SensingEngine::create(bench().lut, options);
  ASSERT_TRUE(engine);
  SensingPipeline pipeline(std::move(*engine), [&clock] { return clock.now(); });
  ASSERT_TRUE(pipeline.start({}));
  ASSERT_TRUE(bench().rig->set_scenario(sim::Scenario{}, 0));
  const auto empty = frame_set(0, 900);
  const size_t cameras = empty.size();
  for (size_t k = 0; k < 40 && pipeline.learning_background(); ++k) {
    clock.advance(kFrame);
    auto frames = empty;
    frames[k % cameras] = cv::Mat();
    push_frames(pipeline, clock, frames);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(wait_for([&] { return !pipeline.learning_background(); })) << pipeline.last_error();
  EXPECT_EQ(pipeline.counters().processing_errors, 0u) << pipeline.last_error();
  pipeline.stop();
}

TEST(SensingPipeline, ACameraThatStopsDeliveringIsLeftOutAndTheRestStillSense) {
  LearntPipeline p;
  ASSERT_NO_FATAL_FAILURE(start_learnt(p));
  SteppedClock& clock = p.clock;
  SensingPipeline& pipeline = *p.pipeline;
  auto& m = p.m;
  auto& results = p.results;
  ASSERT_TRUE(wait_until_idle(pipeline));
  const uint64_t before = pipeline.counters().frame_sets;
  {
    std::lock_guard lock(m);
    results.clear();
  }
  // Every camera delivers a set with nothing on the shell...
  ASSERT_TRUE(bench().rig->set_scenario(sim::Scenario{}, 0));
  push_frames(pipeline, clock, frame_set(0, 940));
  ASSERT_TRUE(wait_until_idle(pipeline));
  EXPECT_EQ(pipeline.counters().frame_sets, before + 1);
  // ...then a finger on the chin, and camera 3 delivers nothing (unplugged).
  ASSERT_TRUE(bench().rig->set_scenario(fingers({{"chin", 0.0}}), 0));
  auto frames = frame_set(100'000'000, 950);
  frames[3] = cv::Mat();
  clock.advance(kFrame);
  push_frames(pipeline, clock, frames);
  // Not at once: the pipeline waits for a camera that delivered lately...
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(pipeline.counters().frame_sets, before + 1);
  EXPECT_FALSE(pipeline.idle());
  // ...and once camera 3 has been silent for longer than that, senses with the other three.
  clock.advance(300'000'000);
  ASSERT_TRUE(wait_until_idle(pipeline));
  EXPECT_EQ(pipeline.counters().frame_sets, before + 2);
  pipeline.stop();
  std::lock_guard lock(m);
  ASSERT_EQ(results.size(), 2u) << pipeline.last_error();
  EXPECT_TRUE(results[0].events.empty());
  ASSERT_EQ(results[1].events.size(), 1u) << results[1].fusion.touches.size() << " touches, " << results[1].fusion.rejected.size() << " rejected";
  EXPECT_EQ(results[1].events[0].phase, TouchPhase::down);
  EXPECT_EQ(pipeline.counters().processing_errors, 0u) << pipeline.last_error();
}

TEST(SensingPipeline, AFullQueueDropsItsOldestFrames) {
  auto engine = SensingEngine::create(bench().lut, {});
  ASSERT_TRUE(engine);
  SteadyClock clock;
  SensingPipeline pipeline(std::move(*engine), [&] { return clock.now(); });
  // Not started: nothing takes the frames; a camera's queue holds four.
  const cv::Mat frame(480, 640, CV_8UC1, cv::Scalar(0));
  for (int k = 0; k < 6; ++k) pipeline.push(0, {frame, clock.now()});
  EXPECT_EQ(pipeline.counters().frames_dropped, 2u);
}

TEST(SensingPipeline, FramesThatArriveOutOfStepAreSetByTheirCaptureTimes) {
  LearntPipeline p;
  ASSERT_NO_FATAL_FAILURE(start_learnt(p));
  SensingPipeline& pipeline = *p.pipeline;
  ASSERT_TRUE(wait_until_idle(pipeline));
  const uint64_t before = pipeline.counters().frame_sets, dropped = pipeline.counters().frames_dropped;
  ASSERT_TRUE(bench().rig->set_scenario(sim::Scenario{}, 0));
  const auto frames = frame_set(0, 960);
  // Camera c captures 1 ms after camera c-1. Camera 3 is slow to deliver: cameras 0-2 have
  // their next frame in before its first arrives. Taking what arrived last would set
  // camera 3's frame with the others' next ones (16.7 ms apart); by capture time, the first
  // set is 3 ms wide and the next frames wait for camera 3's next.
  // The pipeline's clock stays where the learning left it, so that no camera seems silent
  // (that would leave it out of the set on purpose).
  const Nanoseconds t0 = p.clock.now() + kFrame;
  for (int n = 0; n < 2; ++n) {
    for (int c = 0; c < 3; ++c) pipeline.push(c, {frames[static_cast<size_t>(c)], t0 + n * kFrame + c * 1'000'000});
  }
  pipeline.push(3, {frames[3], t0 + 3'000'000});
  ASSERT_TRUE(wait_for([&] { return pipeline.counters().frame_sets == before + 1; }));
  EXPECT_FALSE(pipeline.idle());  // the second frames of cameras 0-2 wait
  pipeline.push(3, {frames[3], t0 + kFrame + 3'000'000});
  ASSERT_TRUE(wait_until_idle(pipeline));
  EXPECT_EQ(pipeline.counters().frame_sets, before + 2);
  EXPECT_EQ(pipeline.counters().frames_dropped, dropped);
  EXPECT_NEAR(pipeline.set_spread().max_ms, 3.0, 1e-6);
}

TEST(SensingPipeline, CaptureThreadsFeedItAndStopCleanly) {
  SensingOptions options;
  options.background_frames = 2;
  auto engine = SensingEngine::create(bench().lut, options);
  ASSERT_TRUE(engine);
  SteadyClock clock;
  SensingPipeline pipeline(std::move(*engine), [&] { return clock.now(); });
  ASSERT_TRUE(bench().rig->set_scenario(sim::Scenario{}, 0));
  std::vector<cv::Mat> still;
  for (size_t c = 0; c < 4; ++c) still.push_back(bench().rig->render(c, 0, 1));
  std::atomic<int> grabbed{0};
  std::vector<SensingPipeline::Grabber> grabbers;
  for (size_t c = 0; c < 4; ++c) {
    grabbers.push_back([&, c]() -> Result<TimedFrame> {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      ++grabbed;
      return TimedFrame{still[c], clock.now()};
    });
  }
  ASSERT_TRUE(pipeline.start(std::move(grabbers)));
  for (int k = 0; k < 300 && pipeline.counters().frame_sets < 5; ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  pipeline.stop();
  EXPECT_GE(pipeline.counters().frame_sets, 5u) << pipeline.last_error();
  EXPECT_FALSE(pipeline.learning_background());
  EXPECT_GT(grabbed.load(), 20);
}

}  // namespace
}  // namespace touchshell::sense
