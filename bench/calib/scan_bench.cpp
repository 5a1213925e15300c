// The compute of the structured-light scan on the default rig, without the capture: decoding
// the 51 captured patterns in four cameras, then triangulation and the dense surface.
//   toolchain/dev.sh bench calib
// The target is 5 s on this machine.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>

#include "touchshell/calib/scan.h"
#include "touchshell/calib/scan_capture.h"
#include "touchshell/core/board.h"
#include "touchshell/sim/rig.h"

namespace touchshell::calib {
namespace {

struct Fixture {
  CircleGrid grid{CirclePatternOptions{}};
  std::vector<std::map<std::string, cv::Mat>> images;  // per camera
  std::vector<CameraFileEntry> cameras;                // the true cameras (benchmarks may)
};

Fixture& fixture() {
  static Fixture* f = [] {
    cv::setNumThreads(1);
    auto* fx = new Fixture;
    auto board = load_board(std::filesystem::path(TOUCHSHELL_SOURCE_DIR) / "board/sim/board.json");
    SteppedClock clock;
    auto rig = board ? sim::Rig::create(*board, clock) : Result<std::unique_ptr<sim::Rig>>(board.error());
    if (!rig) {
      std::fprintf(stderr, "%s\n", rig.error().message.c_str());
      std::exit(1);
    }
    const std::vector<CameraSource*> sources = (*rig)->camera_sources();
    (void)start_cameras(sources);
    auto capture = capture_patterns(sources, (*rig)->projector(), (*rig)->gpio_lines(), fx->grid.patterns(), {}, {});
    if (!capture) {
      std::fprintf(stderr, "%s\n", capture.error().message.c_str());
      std::exit(1);
    }
    fx->images.resize(sources.size());
    for (const auto& [name, per_camera] : capture->images) {
      for (size_t c = 0; c < per_camera.size(); ++c) fx->images[c][name] = per_camera[c];
    }
    const Rigid3d rig_from_gfx3 = (*rig)->truth().gfx3_from_rig().inverse();
    for (const auto& c : (*rig)->truth().cameras()) fx->cameras.push_back({c.name, c.model, c.camera_from_rig * rig_from_gfx3});
    return fx;
  }();
  return *f;
}

void BM_DecodeTriangulateSurface(benchmark::State& state) {
  Fixture& f = fixture();
  size_t reliable = 0;
  for (auto _ : state) {
    std::vector<CameraDecoding> decodings;
    for (const auto& images : f.images) decodings.push_back(*decode_circles(f.grid, images, {}));
    auto scan = reconstruct_surface(f.grid, decodings, f.cameras, {}, {});
    reliable = scan ? static_cast<size_t>(scan->circles_reliable) : 0;
    benchmark::DoNotOptimize(reliable);
  }
  state.counters["circles_reliable"] = static_cast<double>(reliable);
}
BENCHMARK(BM_DecodeTriangulateSurface)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace touchshell::calib

BENCHMARK_MAIN();
