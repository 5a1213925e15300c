// The compute of the structured-light scan on the default rig, without the capture: decoding
// the 51 captured patterns in four cameras, then triangulation and the dense surface.
//   toolchain/dev.sh bench calib
// The target is 5 s on this machine.
#include <benchmark/benchmark.h>

#include "scan_fixture.h"

namespace touchshell::calib {
namespace {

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
