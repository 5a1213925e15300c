#include "touchshell/sense/fusion.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

namespace touchshell::sense {
namespace {

static_assert(kMaxLutCameras <= 8, "a cell's cameras are a byte of bits");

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
  if (!(min_confidence >= 0) || !(join_mm > 0) || min_cameras < 1 || !(min_peak_ratio >= 0) || !(keep_peak_ratio >= 0) || !(max_disparity_mm >= 0) || *std::max_element(agreement_weight.begin() + 1, agreement_weight.end()) <= 0) {
    return make_error("fusion: options out of range");
  }
  return {};
}

std::optional<ProjectedBlob> project_blob(const Blob& blob, int camera, const CameraToProjector& pixels, const LookupTable& lut,
                                          const ProjectorGrid& grid) {
  ProjectedBlob out;
  out.camera = camera;
  out.area_px = blob.area_px;
  out.peak_dn = blob.peak_dn;
  out.peak_ratio = blob.peak_dn / std::max(1.0, blob.background_at_peak_dn);
  if (blob.pixels.empty()) return std::nullopt;
  // One table lookup per pixel, kept in a map of the blob's bounding box so that the
  // midpoints toward each pixel's right, lower and lower-right neighbours (which close the
  // contour where a camera pixel spans more than one cell) cost no further lookups.
  int bx0 = blob.pixels[0].x, by0 = blob.pixels[0].y, bx1 = bx0, by1 = by0;
  for (const cv::Point& p : blob.pixels) {
    bx0 = std::min(bx0, p.x), by0 = std::min(by0, p.y), bx1 = std::max(bx1, p.x), by1 = std::max(by1, p.y);
  }
  const int bw = bx1 - bx0 + 2, bh = by1 - by0 + 2;  // one spare column and row: no bounds tests below
  constexpr float kNone = -1e9f;
  std::vector<Eigen::Vector2f> pro2_at(static_cast<size_t>(bw) * static_cast<size_t>(bh), Eigen::Vector2f(kNone, kNone));
  double w_sum = 0;
  Eigen::Vector2d weighted = Eigen::Vector2d::Zero();
  float cx0 = std::numeric_limits<float>::max(), cy0 = cx0, cx1 = -cx0, cy1 = -cx0;
  for (size_t k = 0; k < blob.pixels.size(); ++k) {
    const cv::Point p = blob.pixels[k];
    const auto sample = pixels.at(p.x, p.y);
    if (!sample) {
      ++out.pixels_unmapped;
      continue;
    }
    ++out.pixels_mapped;
    pro2_at[static_cast<size_t>((p.y - by0) * bw + (p.x - bx0))] = sample->pro2;
    const double w = std::max(0.0f, blob.weights[k]);
    w_sum += w;
    weighted += w * sample->pro2.cast<double>();
    out.confidence += w * sample->confidence;
    cx0 = std::min(cx0, sample->pro2.x()), cy0 = std::min(cy0, sample->pro2.y());
    cx1 = std::max(cx1, sample->pro2.x()), cy1 = std::max(cy1, sample->pro2.y());
  }
  if (out.pixels_mapped == 0 || !(w_sum > 0)) return std::nullopt;
  out.pro2 = weighted / w_sum;
  out.confidence /= w_sum;
  out.sum_dn = w_sum;
  // The glow's width on the surface: the weighted spread of its pixels' PRO2, in mm.
  {
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (size_t k = 0; k < blob.pixels.size(); ++k) {
      const cv::Point p = blob.pixels[k];
      const Eigen::Vector2f& q = pro2_at[static_cast<size_t>((p.y - by0) * bw + (p.x - bx0))];
      if (q.x() == kNone) continue;
      const Eigen::Vector2d d = q.cast<double>() - out.pro2;
      cov += std::max(0.0f, blob.weights[k]) * d * d.transpose();
    }
    cov /= w_sum;
    out.spread_mm = std::sqrt(std::sqrt(std::max(0.0, cov.determinant())) * pixel_area_mm2(lut, out.pro2));
  }
  // The cells, marked in a map of their own bounding box, then read out in row order
  // (sorted, without a sort).
  const float inv_scale = 1.0f / static_cast<float>(grid.scale);
  // PRO2 and the midpoints between them are at least -0.5 (the table's fixed point starts
  // there), so truncation is the floor: std::floor is a library call without SSE4.1.
  auto cell_of = [&](float v) { return static_cast<int>(std::max(0.0f, (v + 0.5f) * inv_scale)); };
  const int gx0 = std::max(0, cell_of(cx0)), gy0 = std::max(0, cell_of(cy0));
  const int gx1 = std::min(grid.width - 1, cell_of(cx1)), gy1 = std::min(grid.height - 1, cell_of(cy1));
  if (gx1 < gx0 || gy1 < gy0) return out;
  const int gw = gx1 - gx0 + 1, gh = gy1 - gy0 + 1;
  std::vector<uint8_t> marked(static_cast<size_t>(gw) * static_cast<size_t>(gh), 0);
  auto mark = [&](const Eigen::Vector2f& pro2) {
    const int x = cell_of(pro2.x()) - gx0, y = cell_of(pro2.y()) - gy0;
    if (x >= 0 && y >= 0 && x < gw && y < gh) marked[static_cast<size_t>(y * gw + x)] = 1;
  };
  for (int y = 0; y + 1 < bh; ++y) {
    for (int x = 0; x + 1 < bw; ++x) {
      const Eigen::Vector2f& c = pro2_at[static_cast<size_t>(y * bw + x)];
      if (c.x() == kNone) continue;
      mark(c);
      const Eigen::Vector2f& right = pro2_at[static_cast<size_t>(y * bw + x + 1)];
      const Eigen::Vector2f& down = pro2_at[static_cast<size_t>((y + 1) * bw + x)];
      if (right.x() != kNone) mark(0.5f * (c + right));
      if (down.x() != kNone) mark(0.5f * (c + down));
      if (right.x() != kNone && down.x() != kNone) mark(0.5f * (right + down));
    }
  }
  int x0 = gw, y0 = gh, x1 = -1, y1 = -1;
  for (int y = 0; y < gh; ++y) {
    for (int x = 0; x < gw; ++x) {
      if (!marked[static_cast<size_t>(y * gw + x)]) continue;
      out.cells.push_back(static_cast<uint32_t>((y + gy0) * grid.width + (x + gx0)));
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
  }
  if (!out.cells.empty()) out.cell_box = cv::Rect(x0 + gx0, y0 + gy0, x1 - x0 + 1, y1 - y0 + 1);
  return out;
}

Result<Fusion> fuse(const std::vector<ProjectedBlob>& blobs, const LookupTable& lut, const ProjectorGrid& grid,
                    const FusionOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  // Association across cameras: the strongest blobs first, each joins the nearest candidate
  // (on the surface) that has no blob of its camera yet and lies within join_mm, or starts
  // one. Blobs of one camera are never joined: segmentation split them on purpose.
  std::vector<size_t> order(blobs.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return blobs[a].sum_dn * blobs[a].confidence > blobs[b].sum_dn * blobs[b].confidence;
  });
  struct Candidate {
    std::vector<size_t> members;
    uint32_t cameras = 0;
    Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
    double weight = 0;
  };
  std::vector<Candidate> candidates;
  std::vector<std::optional<Eigen::Vector3f>> surface_point(blobs.size());  // each blob's, looked up once
  for (size_t i : order) {
    const auto at = lut.projector_at(blobs[i].pro2);
    if (!at) continue;  // lands where the table has no surface
    surface_point[i] = at->gfx3;
    const Eigen::Vector3d g = at->gfx3.cast<double>();
    Candidate* best = nullptr;
    double best_d = options.join_mm;
    for (Candidate& c : candidates) {
      const double d = (c.weighted / c.weight - g).norm();
      // A second blob of a camera close by is a piece of the same glow (split at a bump of
      // it), not a second finger: fingertips are farther apart than half join_mm.
      if ((c.cameras & (1u << blobs[i].camera)) && d > 0.5 * options.join_mm) continue;
      if (d <= best_d) best_d = d, best = &c;
    }
    if (best == nullptr) best = &candidates.emplace_back();
    const double w = std::max(1e-9, blobs[i].sum_dn * blobs[i].confidence);
    best->members.push_back(i);
    best->cameras |= 1u << blobs[i].camera;
    best->weighted += w * g;
    best->weight += w;
  }
  std::vector<std::vector<size_t>> groups;
  for (Candidate& c : candidates) groups.push_back(std::move(c.members));
  const double max_weight = *std::max_element(options.agreement_weight.begin() + 1, options.agreement_weight.end());
  Fusion out;
  for (const auto& members : groups) {
    // Per cell of the fused contour: which cameras cover it, in a map of the members' box.
    cv::Rect box;
    uint32_t all_cameras = 0;
    for (size_t i : members) {
      if (!blobs[i].cells.empty()) box = box.area() == 0 ? blobs[i].cell_box : (box | blobs[i].cell_box);
      all_cameras |= 1u << blobs[i].camera;
    }
    if (box.area() == 0) continue;
    std::vector<uint8_t> cameras_of_cell(static_cast<size_t>(box.area()), 0);
    const auto gw = static_cast<uint32_t>(grid.width);
    for (size_t i : members) {
      for (uint32_t c : blobs[i].cells) {
        cameras_of_cell[static_cast<size_t>((static_cast<int>(c / gw) - box.y) * box.width + (static_cast<int>(c % gw) - box.x))] |=
            static_cast<uint8_t>(1u << blobs[i].camera);
      }
    }
    double agreement = 0;
    size_t contour_cells = 0;
    for (uint8_t mask : cameras_of_cell) {
      if (mask == 0) continue;
      ++contour_cells;
      agreement += options.agreement_weight[static_cast<size_t>(std::popcount(mask))];
    }
    agreement /= max_weight * static_cast<double>(contour_cells);
    // Reliability and position: each camera weighted by its viewing confidence.
    double reliability = 0, weight_sum = 0, peak_ratio = 0, spread = 0;
    Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();
    for (size_t i : members) {
      const double w = blobs[i].confidence * blobs[i].sum_dn;
      reliability += w * blobs[i].confidence;
      pro2 += w * blobs[i].pro2;
      peak_ratio += w * blobs[i].peak_ratio;
      spread += w * blobs[i].spread_mm;
      weight_sum += w;
    }
    if (!(weight_sum > 0)) continue;
    reliability /= weight_sum;
    pro2 /= weight_sum;
    peak_ratio /= weight_sum;
    spread /= weight_sum;
    Touch t;
    t.pro2 = pro2;
    t.agreement = agreement;
    t.reliability = reliability;
    t.confidence = agreement + reliability;
    t.peak_ratio = peak_ratio;
    t.spread_mm = spread;
    t.hover = peak_ratio < options.min_peak_ratio;
    for (int c = 0; c < kMaxLutCameras; ++c) {
      if (all_cameras & (1u << c)) t.cameras.push_back(c);
    }
    if (const auto s = lut.projector_at(pro2)) {
      t.gfx3 = s->gfx3;
      t.normal = s->normal;
      t.region = s->region;
    }
    for (size_t i : members) {
      t.disparity_mm = std::max(t.disparity_mm, static_cast<double>((*surface_point[i] - t.gfx3).norm()));  // members all have one
    }
    if (options.max_disparity_mm > 0 && t.disparity_mm > options.max_disparity_mm) t.hover = t.disparity_hover = true;
    t.area_mm2 = static_cast<double>(contour_cells) * grid.scale * grid.scale * pixel_area_mm2(lut, pro2);
    // Where the table says two or more cameras see the point, one camera alone is not enough.
    int visible = 0;
    if (const auto at = lut.projector_at(pro2)) {
      visible = static_cast<int>(std::count_if(at->cam2.begin(), at->cam2.end(), [](const auto& c) { return c.has_value(); }));
    }
    const bool enough_cameras = static_cast<int>(t.cameras.size()) >= std::min(options.min_cameras, std::max(1, visible));
    const bool sure = t.confidence >= options.min_confidence && enough_cameras && !t.disparity_hover;
    if (sure && !t.hover) {
      out.touches.push_back(t);
    } else {
      // Faint but not hovering-faint: good enough to keep a touch that is already down.
      t.can_continue = sure && peak_ratio >= std::min(options.keep_peak_ratio, options.min_peak_ratio);
      out.rejected.push_back(t);
    }
  }
  std::sort(out.touches.begin(), out.touches.end(), [](const Touch& a, const Touch& b) { return a.confidence > b.confidence; });
  return out;
}

}  // namespace touchshell::sense
