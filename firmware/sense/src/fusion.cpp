#include "touchshell/sense/fusion.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace touchshell::sense {
namespace {

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

// Whether two sorted cell sets come within `reach` cells of each other (Chebyshev).
bool near(const ProjectedBlob& a, const ProjectedBlob& b, const ProjectorGrid& grid, int reach) {
  const auto w = static_cast<uint32_t>(grid.width);
  // Bounding boxes first: blobs of different fingers end here.
  if (a.cell_box.x > b.cell_box.x + b.cell_box.width - 1 + reach || b.cell_box.x > a.cell_box.x + a.cell_box.width - 1 + reach ||
      a.cell_box.y > b.cell_box.y + b.cell_box.height - 1 + reach || b.cell_box.y > a.cell_box.y + a.cell_box.height - 1 + reach) {
    return false;
  }
  for (uint32_t ca : a.cells) {
    const int ax = static_cast<int>(ca % w), ay = static_cast<int>(ca / w);
    for (uint32_t cb : b.cells) {
      const int bx = static_cast<int>(cb % w), by = static_cast<int>(cb / w);
      if (std::abs(ax - bx) <= reach && std::abs(ay - by) <= reach) return true;
    }
  }
  return false;
}

// The surface area of one projector pixel at `pro2`, from its neighbours' points.
double pixel_area_mm2(const LookupTable& lut, const Eigen::Vector2d& pro2) {
  const auto c = lut.projector_at(pro2), r = lut.projector_at(pro2 + Eigen::Vector2d(1, 0)),
             d = lut.projector_at(pro2 + Eigen::Vector2d(0, 1));
  if (!c || !r || !d) return 0;
  return static_cast<double>((r->gfx3 - c->gfx3).cross(d->gfx3 - c->gfx3).norm());
}

}  // namespace

ProjectorGrid ProjectorGrid::for_table(const LookupTable& lut, int scale) {
  const ImageSize p = lut.projector_size();
  return {scale, (p.width + scale - 1) / scale, (p.height + scale - 1) / scale};
}

Status FusionOptions::check() const {
  if (!(min_confidence >= 0) || join_cells < 0 || !(min_peak_ratio >= 0) || *std::max_element(agreement_weight.begin() + 1, agreement_weight.end()) <= 0) {
    return make_error("fusion: options out of range");
  }
  return {};
}

std::optional<ProjectedBlob> project_blob(const Blob& blob, int camera, const LookupTable& lut, const ProjectorGrid& grid) {
  ProjectedBlob out;
  out.camera = camera;
  out.area_px = blob.area_px;
  out.peak_dn = blob.peak_dn;
  out.peak_ratio = blob.peak_dn / std::max(1.0, blob.background_at_peak_dn);
  double w_sum = 0;
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  // The pixel's centre and the midpoints toward its right, lower and lower-right
  // neighbours, so that the contour has no gaps where a camera pixel spans more than one
  // cell: three table lookups a pixel (a bilinear lookup per corner would be sixteen).
  auto mark = [&](const Eigen::Vector2f& pro2) {
    const int cx = static_cast<int>(std::floor((pro2.x() + 0.5f) / static_cast<float>(grid.scale)));
    const int cy = static_cast<int>(std::floor((pro2.y() + 0.5f) / static_cast<float>(grid.scale)));
    if (cx >= 0 && cy >= 0 && cx < grid.width && cy < grid.height) out.cells.push_back(static_cast<uint32_t>(cy * grid.width + cx));
  };
  for (size_t k = 0; k < blob.pixels.size(); ++k) {
    const cv::Point p = blob.pixels[k];
    const auto centre = lut.camera(camera, p.x, p.y);
    if (!centre) {
      ++out.pixels_unmapped;
      continue;
    }
    ++out.pixels_mapped;
    const double w = std::max(0.0f, blob.weights[k]);
    w_sum += w;
    weighted += w * centre->pro2.cast<double>();
    out.confidence += w * centre->confidence;
    mark(centre->pro2);
    const auto right = lut.camera(camera, p.x + 1, p.y), down = lut.camera(camera, p.x, p.y + 1);
    if (right) mark(0.5f * (centre->pro2 + right->pro2));
    if (down) mark(0.5f * (centre->pro2 + down->pro2));
    if (right && down) mark(0.5f * (right->pro2 + down->pro2));
  }
  if (out.pixels_mapped == 0 || !(w_sum > 0)) return std::nullopt;
  out.pro2 = weighted / w_sum;
  out.confidence /= w_sum;
  out.sum_dn = w_sum;
  std::sort(out.cells.begin(), out.cells.end());
  out.cells.erase(std::unique(out.cells.begin(), out.cells.end()), out.cells.end());
  if (!out.cells.empty()) {
    int x0 = grid.width, y0 = grid.height, x1 = -1, y1 = -1;
    for (uint32_t c : out.cells) {
      const int x = static_cast<int>(c % static_cast<uint32_t>(grid.width)), y = static_cast<int>(c / static_cast<uint32_t>(grid.width));
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
    out.cell_box = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  }
  return out;
}

Result<Fusion> fuse(const std::vector<ProjectedBlob>& blobs, const LookupTable& lut, const ProjectorGrid& grid,
                    const FusionOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  // Blobs that touch (within join_cells) are one candidate, even from the same camera.
  std::vector<int> parent(blobs.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (size_t i = 0; i < blobs.size(); ++i) {
    for (size_t j = i + 1; j < blobs.size(); ++j) {
      if (near(blobs[i], blobs[j], grid, options.join_cells)) {
        parent[static_cast<size_t>(find_root(parent, static_cast<int>(i)))] = find_root(parent, static_cast<int>(j));
      }
    }
  }
  std::map<int, std::vector<size_t>> groups;
  for (size_t i = 0; i < blobs.size(); ++i) groups[find_root(parent, static_cast<int>(i))].push_back(i);
  const double max_weight = *std::max_element(options.agreement_weight.begin() + 1, options.agreement_weight.end());
  Fusion out;
  for (const auto& [root, members] : groups) {
    // Per cell of the fused contour: which cameras cover it.
    std::map<uint32_t, uint32_t> cameras_of_cell;
    uint32_t all_cameras = 0;
    for (size_t i : members) {
      for (uint32_t c : blobs[i].cells) cameras_of_cell[c] |= 1u << blobs[i].camera;
      all_cameras |= 1u << blobs[i].camera;
    }
    if (cameras_of_cell.empty()) continue;
    double agreement = 0;
    for (const auto& [cell, mask] : cameras_of_cell) {
      agreement += options.agreement_weight[static_cast<size_t>(std::popcount(mask))];
    }
    agreement /= max_weight * static_cast<double>(cameras_of_cell.size());
    // Reliability and position: each camera weighted by its viewing confidence.
    double reliability = 0, weight_sum = 0, peak_ratio = 0;
    Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();
    for (size_t i : members) {
      const double w = blobs[i].confidence * blobs[i].sum_dn;
      reliability += w * blobs[i].confidence;
      pro2 += w * blobs[i].pro2;
      peak_ratio += w * blobs[i].peak_ratio;
      weight_sum += w;
    }
    if (!(weight_sum > 0)) continue;
    reliability /= weight_sum;
    pro2 /= weight_sum;
    peak_ratio /= weight_sum;
    Touch t;
    t.pro2 = pro2;
    t.agreement = agreement;
    t.reliability = reliability;
    t.confidence = agreement + reliability;
    t.peak_ratio = peak_ratio;
    t.hover = peak_ratio < options.min_peak_ratio;
    for (int c = 0; c < kMaxLutCameras; ++c) {
      if (all_cameras & (1u << c)) t.cameras.push_back(c);
    }
    if (const auto s = lut.projector_at(pro2)) {
      t.gfx3 = s->gfx3;
      t.normal = s->normal;
      t.region = s->region;
    }
    t.area_mm2 = static_cast<double>(cameras_of_cell.size()) * grid.scale * grid.scale * pixel_area_mm2(lut, pro2);
    (t.confidence >= options.min_confidence && !t.hover ? out.touches : out.rejected).push_back(t);
  }
  std::sort(out.touches.begin(), out.touches.end(), [](const Touch& a, const Touch& b) { return a.confidence > b.confidence; });
  return out;
}

}  // namespace touchshell::sense
