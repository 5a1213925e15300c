// Sensing per frame set on the default rig (4 cameras, 640 x 480): segmentation of each
// camera's frame, the blobs into projector space, and fusion, with one and with three
// fingers in contact. DESIGN.md's budget is well under 2 ms on one core.
//   toolchain/dev.sh bench sense
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sense/fusion.h"
#include "touchshell/sim/rig.h"

namespace touchshell::sense {
namespace {

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "%s\n", what.c_str());
  std::exit(1);
}

struct Fixture {
  std::optional<LookupTable> lut;
  ProjectorGrid grid;
  std::vector<BackgroundModel> backgrounds;
  std::vector<cv::Mat> one_finger, three_fingers;  // per camera
};

Fixture& fixture() {
  static Fixture* f = [] {
    auto* fx = new Fixture;
    auto board = load_board(std::filesystem::path(TOUCHSHELL_SOURCE_DIR) / "board/sim");
    if (!board) die(board.error().message);
    SteppedClock clock;
    auto rig = sim::Rig::create(*board, clock);
    if (!rig) die(rig.error().message);
    if (!set_ir_mode((*rig)->gpio_lines(), true)) die("IR mode");
    // The true table: benchmarks, like tests, may read the truth.
    auto lut = eval::true_lookup_table((*rig)->truth(), "sim");
    if (!lut) die(lut.error().message);
    fx->lut.emplace(std::move(*lut));
    fx->grid = ProjectorGrid::for_table(*fx->lut, 4);
    for (size_t c = 0; c < (*rig)->camera_count(); ++c) {
      std::vector<cv::Mat> frames;
      for (uint64_t k = 0; k < 6; ++k) frames.push_back((*rig)->render(c, 0, 1000 + k));
      auto m = BackgroundModel::learn(frames, {});
      if (!m) die(m.error().message);
      fx->backgrounds.push_back(std::move(*m));
    }
    auto capture = [&](const std::vector<std::string>& spots, std::vector<cv::Mat>& out) {
      sim::Scenario s;
      for (const auto& spot : spots) {
        s.actors.push_back({spot, sim::ActorKind::finger, false, {{0.0, sim::SpotTarget{spot}, 0.0}, {1.0, std::nullopt, std::nullopt}}});
      }
      if (!(*rig)->set_scenario(s, 0)) die("scenario");
      for (size_t c = 0; c < (*rig)->camera_count(); ++c) out.push_back((*rig)->render(c, 100'000'000, 7));
    };
    capture({"left_cheek"}, fx->one_finger);
    capture({"left_cheek", "right_cheek", "forehead"}, fx->three_fingers);
    return fx;
  }();
  return *f;
}

void run(benchmark::State& state, const std::vector<cv::Mat>& frames) {
  Fixture& f = fixture();
  size_t touches = 0;
  for (auto _ : state) {
    std::vector<ProjectedBlob> blobs;
    for (size_t c = 0; c < frames.size(); ++c) {
      auto seg = segment(frames[c], f.backgrounds[c], {});
      for (const Blob& b : seg->blobs) {
        if (auto p = project_blob(b, static_cast<int>(c), *f.lut, f.grid)) blobs.push_back(std::move(*p));
      }
    }
    auto fused = fuse(blobs, *f.lut, f.grid, {});
    touches = fused->touches.size();
    benchmark::DoNotOptimize(touches);
  }
  state.counters["touches"] = static_cast<double>(touches);
}

// The baseline of DESIGN.md §5, in the same run: the straightforward OpenCV segmentation
// (absdiff against the background, threshold, connected components) of the four frames,
// without any projection or fusion. Compare the ratio, not the milliseconds: this VM's
// speed varies by 2x over minutes.
void BM_StraightforwardOpenCvSegmentation(benchmark::State& state) {
  Fixture& f = fixture();
  std::vector<cv::Mat> means;
  for (const auto& b : f.backgrounds) {
    cv::Mat m;
    b.mean().convertTo(m, CV_8U);
    means.push_back(m);
  }
  for (auto _ : state) {
    int components = 0;
    for (size_t c = 0; c < f.three_fingers.size(); ++c) {
      cv::Mat diff, mask, labels, stats, centroids;
      cv::absdiff(f.three_fingers[c], means[c], diff);
      cv::threshold(diff, mask, 10, 255, cv::THRESH_BINARY);
      components += cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    }
    benchmark::DoNotOptimize(components);
  }
}
BENCHMARK(BM_StraightforwardOpenCvSegmentation)->Unit(benchmark::kMicrosecond);

void BM_SenseFrameSetOneFinger(benchmark::State& state) { run(state, fixture().one_finger); }
void BM_SenseFrameSetThreeFingers(benchmark::State& state) { run(state, fixture().three_fingers); }
BENCHMARK(BM_SenseFrameSetOneFinger)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SenseFrameSetThreeFingers)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace touchshell::sense

BENCHMARK_MAIN();
