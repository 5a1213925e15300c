// Ray-casting throughput on igea for 2 million camera-like rays:
//   build/bench/core_bench --benchmark_format=json --benchmark_filter=RayCast
// Each benchmark reports rays_per_second (median over repetitions with
// --benchmark_repetitions=N --benchmark_report_aggregates_only=true).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/mesh_io.h"
#include "touchshell/core/ray_caster.h"
#include "touchshell/core/rigid_transform.h"

namespace touchshell {
namespace {

struct Scene {
  RayCaster caster;
  std::vector<Ray> rays;
  size_t hits = 0;
};

// igea scaled to a life-size head (~200 mm tall) and a 1632 x 1225 (2.0 Mpx) camera 400 mm
// in front of the face, framed so that the head fills the image (most rays hit, as on a
// rig): every pixel's ray, in row order as a camera makes them.
Scene& scene() {
  static Scene* instance = [] {
    const std::filesystem::path path = std::filesystem::path(TOUCHSHELL_SHARED_DIR) / "data/meshes/igea.obj";
    auto mesh = read_mesh(path);
    if (!mesh) {
      std::fprintf(stderr, "%s\n", mesh.error().message.c_str());
      std::exit(1);
    }
    const auto box = bounding_box(*mesh);
    const double scale = 200.0 / box.sizes().y();
    const Rigid3d world_from_mesh(Eigen::Quaterniond::Identity(), -scale * box.center().cast<double>());
    const TriangleMesh head = transformed(*mesh, scale, world_from_mesh);
    auto caster = RayCaster::create(head);
    if (!caster) {
      std::fprintf(stderr, "%s\n", caster.error().message.c_str());
      std::exit(1);
    }
    const CameraModel camera({1632, 1225}, {2400, 2400, 815.5, 612.0}, {-0.1, 0.05, 0, 0, 0});
    const Rigid3d world_from_camera =
        camera_from_world_look_at({0, 0, 400}, {0, 0, 0}, {0, 1, 0}).inverse();
    auto* s = new Scene{std::move(*caster), {}, 0};
    s->rays.reserve(1632 * 1225);
    for (int y = 0; y < 1225; ++y) {
      for (int x = 0; x < 1632; ++x) {
        const Eigen::Vector3d dir = world_from_camera.rotation * *camera.unproject({x, y});
        s->rays.push_back({world_from_camera.translation.cast<float>(), dir.cast<float>()});
      }
    }
    return s;
  }();
  return *instance;
}

void BM_RayCastIgea2M(benchmark::State& state) {
  Scene& s = scene();
  std::vector<RayHit> hits(s.rays.size());
  const CastOptions options{.threads = static_cast<unsigned>(state.range(0)),
                            .coherent = state.range(1) != 0};
  for (auto _ : state) {
    s.caster.cast(s.rays, hits, options);
    benchmark::DoNotOptimize(hits.data());
  }
  size_t hit_count = 0;
  for (const auto& h : hits) hit_count += h.hit ? 1 : 0;
  state.counters["rays"] = static_cast<double>(s.rays.size());
  state.counters["hit_fraction"] = static_cast<double>(hit_count) / s.rays.size();
  state.counters["rays_per_second"] = benchmark::Counter(
      static_cast<double>(s.rays.size()), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_RayCastIgea2M)
    ->ArgNames({"threads", "coherent"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_BuildIgeaScene(benchmark::State& state) {
  const std::filesystem::path path = std::filesystem::path(TOUCHSHELL_SHARED_DIR) / "data/meshes/igea.obj";
  auto mesh = read_mesh(path);
  if (!mesh) {
    state.SkipWithError(mesh.error().message.c_str());
    return;
  }
  for (auto _ : state) {
    auto caster = RayCaster::create(*mesh);
    benchmark::DoNotOptimize(caster);
  }
}
BENCHMARK(BM_BuildIgeaScene)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace touchshell

BENCHMARK_MAIN();
