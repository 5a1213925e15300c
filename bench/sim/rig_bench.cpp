// Simulated camera frames: the time to form one frame set (every camera once).
//   build/bench/sim_bench --benchmark_format=json
// Real time on the default rig needs 4 cameras x 60 fps = 240 frames/s, so a frame set must
// take under 16.7 ms on the cores the daemon gives the simulator.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/sim/rig.h"

namespace touchshell::sim {
namespace {

struct Fixture {
  SteppedClock clock;
  std::unique_ptr<Rig> rig;
  cv::Mat pattern;
};

Fixture& fixture() {
  static Fixture* f = [] {
    // One core, as the question is: OpenCV would otherwise spread blur and remap over a
    // thread pool, which on a shared two-core machine mostly adds noise.
    cv::setNumThreads(1);
    auto* fx = new Fixture;
    auto board = load_board(std::filesystem::path(TOUCHSHELL_SOURCE_DIR) / "board/sim/board.json");
    if (!board) {
      std::fprintf(stderr, "%s\n", board.error().message.c_str());
      std::exit(1);
    }
    auto rig = Rig::create(*board, fx->clock);
    if (!rig) {
      std::fprintf(stderr, "%s\n", rig.error().message.c_str());
      std::exit(1);
    }
    fx->rig = std::move(*rig);
    fx->pattern = cv::Mat(1080, 1920, CV_8UC1, cv::Scalar(0));
    for (int y = 20; y < 1080; y += 40) {
      for (int x = 20; x < 1920; x += 40) cv::circle(fx->pattern, {x, y}, 9, cv::Scalar(255), cv::FILLED);
    }
    return fx;
  }();
  return *f;
}

void set_mode(Rig& rig, bool ir) { (void)set_ir_mode(rig.gpio_lines(), ir); }

void BM_IrFrameSetThreeFingers(benchmark::State& state) {
  Fixture& f = fixture();
  set_mode(*f.rig, true);
  Scenario s;
  for (const char* spot : {"left_cheek", "forehead", "chin"}) {
    s.actors.push_back({spot, ActorKind::finger, false, {{0, SpotTarget{spot}, 0.0}, {1000, std::nullopt, std::nullopt}}});
  }
  if (auto status = f.rig->set_scenario(s, 0); !status) state.SkipWithError(status.error().message.c_str());
  uint64_t sequence = 0;
  for (auto _ : state) {
    for (size_t cam = 0; cam < f.rig->camera_count(); ++cam) {
      benchmark::DoNotOptimize(f.rig->render(cam, 100'000'000, sequence).data);
    }
    ++sequence;
  }
  (void)f.rig->set_scenario(Scenario{}, 0);
  state.counters["camera_frames_per_second"] =
      benchmark::Counter(static_cast<double>(f.rig->camera_count()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_IrFrameSetThreeFingers)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VisibleFrameSet1080pPattern(benchmark::State& state) {
  Fixture& f = fixture();
  set_mode(*f.rig, false);
  (void)f.rig->projector().show(f.pattern);
  f.clock.advance(1'000'000'000);
  uint64_t sequence = 0;
  for (auto _ : state) {
    for (size_t cam = 0; cam < f.rig->camera_count(); ++cam) {
      benchmark::DoNotOptimize(f.rig->render(cam, f.clock.now(), sequence).data);
    }
    ++sequence;
  }
  state.counters["camera_frames_per_second"] =
      benchmark::Counter(static_cast<double>(f.rig->camera_count()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_VisibleFrameSet1080pPattern)->Unit(benchmark::kMillisecond)->UseRealTime();

// show(): gamma and the scattering blur of a 1080p image, once per pattern change.
void BM_Show1080pPattern(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) benchmark::DoNotOptimize(f.rig->projector().show(f.pattern));
}
BENCHMARK(BM_Show1080pPattern)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace touchshell::sim

BENCHMARK_MAIN();
