// The lookup table of the default rig: building it (4 x 640 x 480 camera pixels and
// 1920 x 1080 projector pixels) on 1 and 2 threads, loading it back, and its queries.
//   toolchain/dev.sh bench calib --benchmark_filter=Lut
// The target for the build is 3 s on this machine's 2 cores.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>

#include "scan_fixture.h"
#include "touchshell/calib/lut_builder.h"

namespace touchshell::calib {
namespace {

struct LutFixture {
  TriangleMesh surface;
  LutInput input;
};

LutFixture& lut_fixture() {
  static LutFixture* f = [] {
    Fixture& scan_fx = fixture();
    std::vector<CameraDecoding> decodings;
    for (const auto& images : scan_fx.images) decodings.push_back(*decode_circles(scan_fx.grid, images, {}));
    auto scan = reconstruct_surface(scan_fx.grid, decodings, scan_fx.cameras, {}, {});
    if (!scan) {
      std::fprintf(stderr, "%s\n", scan.error().message.c_str());
      std::exit(1);
    }
    auto* lf = new LutFixture;
    lf->surface = scan->surface.mesh;
    for (const auto& c : scan_fx.cameras) lf->input.cameras.push_back({c.name, c.model, c.camera_from_gfx3});
    lf->input.projector = {"proj0", scan_fx.projector, scan_fx.projector_from_gfx3};
    lf->input.surface = &lf->surface;
    lf->input.board_id = "sim";
    lf->input.calibration_id = "bench";
    return lf;
  }();
  return *f;
}

void BM_LutBuild(benchmark::State& state) {
  LutFixture& f = lut_fixture();
  size_t bytes = 0;
  for (auto _ : state) {
    auto lut = build_lookup_table(f.input, {.threads = static_cast<unsigned>(state.range(0))});
    bytes = lut ? lut->bytes().size() : 0;
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_LutBuild)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// mmap plus every check, the CRC of the whole file included.
void BM_LutLoad(benchmark::State& state) {
  LutFixture& f = lut_fixture();
  const auto file = std::filesystem::temp_directory_path() / ("touchshell-lut-bench-" + std::to_string(getpid()) + ".bin");
  if (!build_lookup_table(f.input, {})->write(file)) std::exit(1);
  for (auto _ : state) {
    auto lut = LookupTable::load(file, {"sim", 4});
    benchmark::DoNotOptimize(lut->projector_entries());
  }
  std::filesystem::remove(file);
}
BENCHMARK(BM_LutLoad)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LutQueries(benchmark::State& state) {
  static const LookupTable& lut = *[] {
    auto built = build_lookup_table(lut_fixture().input, {});
    if (!built) std::exit(1);
    return new LookupTable(std::move(*built));
  }();
  double x = 200, y = 150;
  for (auto _ : state) {
    x = x > 440 ? 200 : x + 0.37;
    y = y > 330 ? 150 : y + 0.23;
    auto c = lut.camera_at(0, {x, y});
    if (c) {
      auto p = lut.projector_at(c->pro2.cast<double>());
      benchmark::DoNotOptimize(p);
    }
  }
}
BENCHMARK(BM_LutQueries);  // one camera_at and one projector_at per iteration

}  // namespace
}  // namespace touchshell::calib
