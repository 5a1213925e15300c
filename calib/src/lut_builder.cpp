#include "touchshell/calib/lut_builder.h"

#include <fmt/format.h>

#include <algorithm>
#include <thread>

#include "touchshell/core/log.h"
#include "touchshell/core/ray_caster.h"

namespace touchshell::calib {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("lut");
  return l;
}

// Runs fn(begin, end) over [0, count) split across threads.
template <typename Fn>
void parallel_for(int count, unsigned threads, Fn fn) {
  threads = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(std::max(1, count))));
  if (threads == 1) {
    fn(0, count);
    return;
  }
  std::vector<std::jthread> workers;
  const int chunk = (count + static_cast<int>(threads) - 1) / static_cast<int>(threads);
  for (unsigned t = 1; t < threads; ++t) {
    const int begin = std::min(count, static_cast<int>(t) * chunk), end = std::min(count, begin + chunk);
    workers.emplace_back([&fn, begin, end] { fn(begin, end); });
  }
  fn(0, std::min(count, chunk));
}

// Rows of samples, computed in parallel, joined in pixel order.
template <typename Sample, typename RowFn>
std::vector<std::pair<uint32_t, Sample>> sample_rows(ImageSize size, unsigned threads, RowFn row_fn) {
  std::vector<std::vector<std::pair<uint32_t, Sample>>> rows(static_cast<size_t>(size.height));
  parallel_for(size.height, threads, [&](int begin, int end) {
    for (int y = begin; y < end; ++y) row_fn(y, rows[static_cast<size_t>(y)]);
  });
  size_t total = 0;
  for (const auto& row : rows) total += row.size();
  std::vector<std::pair<uint32_t, Sample>> out;
  out.reserve(total);
  for (auto& row : rows) out.insert(out.end(), std::make_move_iterator(row.begin()), std::make_move_iterator(row.end()));
  return out;
}

}  // namespace

Status LutBuildOptions::check() const {
  if (!(visibility_tolerance_mm > 0 && visibility_tolerance_mm < 100)) {
    return make_error("lut: visibility_tolerance_mm must be in (0, 100)");
  }
  return {};
}

Result<LookupTable> build_lookup_table(const LutInput& input, const LutBuildOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  if (input.surface == nullptr) return make_error("lut: no surface to build on");
  if (input.cameras.empty() || input.cameras.size() > kMaxLutCameras) {
    return make_error(fmt::format("lut: {} cameras; 1 to {} are supported", input.cameras.size(), kMaxLutCameras));
  }
  auto caster = RayCaster::create(*input.surface);
  if (!caster) return make_error("lut: " + caster.error().message);
  const unsigned threads = options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
  const float tolerance = options.visibility_tolerance_mm;
  const size_t cameras = input.cameras.size();

  // Whether each point is the first surface point on the way from its centre.
  auto visible = [&](const std::vector<Eigen::Vector3f>& centres, const std::vector<Eigen::Vector3f>& points) {
    std::vector<Ray> rays(points.size());
    std::vector<float> lengths(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3f d = points[i] - centres[i];
      lengths[i] = d.norm();
      rays[i] = Ray{centres[i], d / lengths[i], 0.0f, lengths[i] + 1.0f};
    }
    std::vector<RayHit> hits(rays.size());
    caster->cast(rays, hits, {.threads = 1, .coherent = false});
    std::vector<bool> out(points.size());
    for (size_t i = 0; i < points.size(); ++i) out[i] = hits[i].hit && hits[i].distance >= lengths[i] - tolerance;
    return out;
  };
  // The surface points of a row of pixels seen from `centre` through `model`.
  auto cast_row = [&](const CameraModel& model, const Rigid3d& gfx3_from_device, int y, std::vector<int>& xs,
                      std::vector<Eigen::Vector3f>& points, std::vector<Eigen::Vector3f>& normals,
                      std::vector<Eigen::Vector3f>& directions) {
    const Eigen::Vector3f centre = gfx3_from_device.translation.cast<float>();
    std::vector<Ray> rays;
    std::vector<int> ray_x;
    for (int x = 0; x < model.size().width; ++x) {
      auto ray = model.unproject({x, y});
      if (!ray) continue;
      rays.push_back(Ray{centre, (gfx3_from_device.rotation * *ray).cast<float>()});
      ray_x.push_back(x);
    }
    std::vector<RayHit> hits(rays.size());
    caster->cast(rays, hits, {.threads = 1, .coherent = true});
    for (size_t i = 0; i < rays.size(); ++i) {
      if (!hits[i].hit) continue;
      xs.push_back(ray_x[i]);
      points.push_back(rays[i].origin + hits[i].distance * rays[i].direction);
      normals.push_back(hits[i].normal);
      directions.push_back(rays[i].direction.normalized());
    }
  };

  LutContents contents;
  contents.projector = input.projector.model.size();
  contents.board_id = input.board_id;
  contents.calibration_id = input.calibration_id;
  const Rigid3d gfx3_from_projector = input.projector.from_gfx3.inverse();
  const Eigen::Vector3f projector_centre = gfx3_from_projector.translation.cast<float>();

  for (const LutView& view : input.cameras) {
    const ImageSize size = view.model.size();
    contents.cameras.push_back(size);
    const Rigid3d gfx3_from_camera = view.from_gfx3.inverse();
    contents.camera_samples.push_back(sample_rows<CameraSample>(size, threads, [&](int y, auto& out) {
      std::vector<int> xs;
      std::vector<Eigen::Vector3f> points, normals, directions;
      cast_row(view.model, gfx3_from_camera, y, xs, points, normals, directions);
      std::vector<CameraSample> candidates;
      std::vector<uint32_t> pixels;
      std::vector<Eigen::Vector3f> kept, centres;
      for (size_t i = 0; i < points.size(); ++i) {
        auto pro = input.projector.model.project(input.projector.from_gfx3 * points[i].cast<double>());
        if (!pro || !input.projector.model.contains(*pro)) continue;
        CameraSample s;
        s.gfx3 = points[i];
        s.normal = normals[i];
        s.confidence = std::abs(normals[i].dot(directions[i]));
        s.pro2 = pro->cast<float>();
        candidates.push_back(s);
        pixels.push_back(static_cast<uint32_t>(y * size.width + xs[i]));
        kept.push_back(points[i]);
        centres.push_back(projector_centre);
      }
      const std::vector<bool> reached = visible(centres, kept);
      for (size_t i = 0; i < candidates.size(); ++i) {
        if (reached[i]) out.emplace_back(pixels[i], candidates[i]);
      }
    }));
  }

  std::vector<Rigid3d> gfx3_from_cameras;
  for (const auto& c : input.cameras) gfx3_from_cameras.push_back(c.from_gfx3.inverse());
  contents.projector_samples = sample_rows<ProjectorSample>(contents.projector, threads, [&](int y, auto& out) {
    std::vector<int> xs;
    std::vector<Eigen::Vector3f> points, normals, directions;
    cast_row(input.projector.model, gfx3_from_projector, y, xs, points, normals, directions);
    std::vector<Eigen::Vector3f> seen_points, centres;
    std::vector<std::pair<size_t, size_t>> owner;  // (sample in this row, camera)
    std::vector<Eigen::Vector2f> pixels;
    const size_t first = out.size();
    for (size_t i = 0; i < points.size(); ++i) {
      ProjectorSample s;
      s.gfx3 = points[i];
      s.normal = normals[i];
      out.emplace_back(static_cast<uint32_t>(y * contents.projector.width + xs[i]), s);
      for (size_t c = 0; c < cameras; ++c) {
        auto px = input.cameras[c].model.project(input.cameras[c].from_gfx3 * points[i].cast<double>());
        if (!px || !input.cameras[c].model.contains(*px)) continue;
        seen_points.push_back(points[i]);
        centres.push_back(gfx3_from_cameras[c].translation.cast<float>());
        owner.emplace_back(out.size() - 1 - first, c);
        pixels.push_back(px->cast<float>());
      }
    }
    const std::vector<bool> seen = visible(centres, seen_points);
    for (size_t i = 0; i < seen_points.size(); ++i) {
      if (seen[i]) out[first + owner[i].first].second.cam2[owner[i].second] = pixels[i];
    }
  });

  auto lut = LookupTable::assemble(contents);
  if (!lut) return lut.error();
  logger().info("lut: {} bytes; projector {} of {} pixels covered", lut->bytes().size(), lut->projector_entries(),
                static_cast<size_t>(contents.projector.width) * static_cast<size_t>(contents.projector.height));
  return lut;
}

}  // namespace touchshell::calib
