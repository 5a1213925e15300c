#include "touchshell/render/face_landmarks.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "touchshell/core/ray_caster.h"

namespace touchshell::render {
namespace {

constexpr float kNone = std::numeric_limits<float>::quiet_NaN();

// The face seen from in front: heights along the frame's forward, on a grid across it.
// (x, y) in mm: x toward the patient's left, y up, both from the first nose tip estimate.
struct HeightMap {
  cv::Mat1f raw, smooth;  // NaN where no surface lies in front
  double cell = 1, x0 = 0, y0 = 0;  // x of column 0, y of row 0 (the map's top)
  Eigen::Vector3d origin, ex, ey, ez;

  // Bilinear, NaN outside the map or next to a cell without surface.
  float at(const cv::Mat1f& m, const Eigen::Vector2d& xy) const {
    const double c = (xy.x() - x0) / cell, r = (y0 - xy.y()) / cell;
    if (!(c >= 0 && r >= 0 && c < m.cols - 1 && r < m.rows - 1)) return kNone;
    const int c0 = static_cast<int>(c), r0 = static_cast<int>(r);
    const float fc = static_cast<float>(c - c0), fr = static_cast<float>(r - r0);
    const float a = m(r0, c0), b = m(r0, c0 + 1), d = m(r0 + 1, c0), e = m(r0 + 1, c0 + 1);
    return (1 - fr) * ((1 - fc) * a + fc * b) + fr * ((1 - fc) * d + fc * e);
  }
  Eigen::Vector3d point(const Eigen::Vector2d& xy) const {
    float h = at(raw, xy);
    if (std::isnan(h)) h = at(smooth, xy);
    return origin + xy.x() * ex + xy.y() * ey + static_cast<double>(h) * ez;
  }
};

// A Gaussian smoothing that ignores cells without surface (normalised by the weight of the
// cells that have one) and leaves those cells empty.
cv::Mat1f masked_smoothing(const cv::Mat1f& m, double sigma_cells) {
  cv::Mat1f value(m.size()), weight(m.size());
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      const bool known = !std::isnan(m(r, c));
      value(r, c) = known ? m(r, c) : 0.0f;
      weight(r, c) = known ? 1.0f : 0.0f;
    }
  }
  cv::GaussianBlur(value, value, cv::Size(), sigma_cells, sigma_cells, cv::BORDER_CONSTANT);
  cv::GaussianBlur(weight, weight, cv::Size(), sigma_cells, sigma_cells, cv::BORDER_CONSTANT);
  cv::Mat1f out(m.size(), kNone);
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      if (!std::isnan(m(r, c)) && weight(r, c) > 1e-3f) out(r, c) = value(r, c) / weight(r, c);
    }
  }
  return out;
}

// The fine relief: the height less a local plane fitted to it with Gaussian weights of
// `sigma_cells` (cells without surface left out). A plane, not a mean, so that near the
// scan's edge, where the neighbourhood is one-sided, a sloping face is not read as a ridge
// or a hollow: the chin sits on the shell's lower edge.
cv::Mat1f relief_of(const cv::Mat1f& h, double sigma_cells) {
  // Weighted sums of 1, x, y, xx, xy, yy, h, hx, hy over each neighbourhood (coordinates in
  // cells from the map's centre, so that the sums stay well conditioned).
  const double cx = h.cols / 2.0, cy = h.rows / 2.0;
  std::array<cv::Mat1d, 9> m;
  for (cv::Mat1d& a : m) a = cv::Mat1d(h.size(), 0.0);
  for (int r = 0; r < h.rows; ++r) {
    for (int c = 0; c < h.cols; ++c) {
      if (std::isnan(h(r, c))) continue;
      const double x = c - cx, y = r - cy, v = h(r, c);
      const double terms[9] = {1, x, y, x * x, x * y, y * y, v, v * x, v * y};
      for (int k = 0; k < 9; ++k) m[static_cast<size_t>(k)](r, c) = terms[k];
    }
  }
  for (cv::Mat1d& a : m) cv::GaussianBlur(a, a, cv::Size(), sigma_cells, sigma_cells, cv::BORDER_CONSTANT);
  cv::Mat1f out(h.size(), kNone);
  for (int r = 0; r < h.rows; ++r) {
    for (int c = 0; c < h.cols; ++c) {
      if (std::isnan(h(r, c))) continue;
      const auto at = [&](int k) { return m[static_cast<size_t>(k)](r, c); };
      Eigen::Matrix3d a;
      a << at(0), at(1), at(2), at(1), at(3), at(4), at(2), at(4), at(5);
      const Eigen::Vector3d b(at(6), at(7), at(8));
      const Eigen::Vector3d plane = a.ldlt().solve(b);
      if (!plane.allFinite()) continue;
      const double x = c - cx, y = r - cy;
      out(r, c) = static_cast<float>(h(r, c) - (plane(0) + plane(1) * x + plane(2) * y));
    }
  }
  return out;
}

Result<HeightMap> height_map(const TriangleMesh& surface, const Eigen::Vector3d& origin, const Eigen::Vector3d& ex,
                             const Eigen::Vector3d& ey, const Eigen::Vector3d& ez, const LandmarkOptions& o) {
  TriangleMesh mesh = surface;
  if (mesh.normals.size() != mesh.positions.size()) mesh.normals = vertex_normals(mesh.positions, mesh.triangles);
  auto caster = RayCaster::create(mesh);
  if (!caster) return caster.error();
  HeightMap map;
  map.cell = o.cell_mm, map.x0 = -o.half_width_mm, map.y0 = o.above_mm;
  map.origin = origin, map.ex = ex, map.ey = ey, map.ez = ez;
  const int cols = static_cast<int>(std::lround(2 * o.half_width_mm / o.cell_mm)) + 1;
  const int rows = static_cast<int>(std::lround((o.above_mm + o.below_mm) / o.cell_mm)) + 1;
  // Rays start well in front of the nose tip and look back along the face's forward.
  constexpr double kFront = 400;
  std::vector<Ray> rays(static_cast<size_t>(rows) * static_cast<size_t>(cols));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const Eigen::Vector3d start = origin + (map.x0 + c * map.cell) * ex + (map.y0 - r * map.cell) * ey + kFront * ez;
      Ray& ray = rays[static_cast<size_t>(r) * static_cast<size_t>(cols) + static_cast<size_t>(c)];
      ray.origin = start.cast<float>();
      ray.direction = (-ez).cast<float>();
    }
  }
  std::vector<RayHit> hits(rays.size());
  caster->cast(rays, hits);
  map.raw = cv::Mat1f(rows, cols, kNone);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const RayHit& hit = hits[static_cast<size_t>(r) * static_cast<size_t>(cols) + static_cast<size_t>(c)];
      if (hit.hit) map.raw(r, c) = static_cast<float>(kFront - hit.distance);
    }
  }
  map.smooth = masked_smoothing(map.raw, o.smoothing_mm / o.cell_mm);
  return map;
}

// The face's midline on the map: a line through `through` (its direction `up`, unit, and its
// normal `left`, toward the patient's left).
struct Midline {
  Eigen::Vector2d through = Eigen::Vector2d::Zero(), up = Eigen::Vector2d::UnitY(), left = Eigen::Vector2d::UnitX();
  double asymmetry_mm = std::numeric_limits<double>::infinity();
  // A point `along` mm up the line from `through` and `across` mm toward the left.
  Eigen::Vector2d at(double along, double across) const { return through + along * up + across * left; }
};

// The asymmetry of the map about a line: heights at mirrored points compared, less the best
// linear left-right tilt (a face seen a little from the side is higher on one side).
Midline mirror_fit(const HeightMap& map, const Eigen::Vector2d& tip, double slope, double offset) {
  Midline m;
  const double s = std::sqrt(1 + slope * slope);
  m.up = Eigen::Vector2d(slope, 1) / s;
  m.left = Eigen::Vector2d(1, -slope) / s;
  m.through = tip + offset * m.left;
  double rd = 0, dd = 0, rr = 0;
  size_t n = 0;
  for (double along = -80; along <= 50; along += 2) {
    for (double across = 3; across <= 60; across += 2) {
      const float a = map.at(map.smooth, m.at(along, across)), b = map.at(map.smooth, m.at(along, -across));
      if (std::isnan(a) || std::isnan(b)) continue;
      const double r = static_cast<double>(a) - static_cast<double>(b);
      rd += r * across, dd += across * across, rr += r * r;
      ++n;
    }
  }
  if (n < 200) return m;
  m.asymmetry_mm = std::sqrt(std::max(0.0, (rr - rd * rd / dd) / static_cast<double>(n)));
  return m;
}

Midline find_midline(const HeightMap& map, const Eigen::Vector2d& tip) {
  Midline best;
  const auto consider = [&](double slope, double offset) {
    const Midline m = mirror_fit(map, tip, slope, offset);
    if (m.asymmetry_mm < best.asymmetry_mm) best = m;
  };
  // Coarse over a head rolled up to 20 degrees either way, then fine about the best.
  for (double slope = -0.36; slope <= 0.36 + 1e-9; slope += 0.02) {
    for (double offset = -4; offset <= 4 + 1e-9; offset += 1) consider(slope, offset);
  }
  const double s0 = best.up.x() / best.up.y(), o0 = (best.through - tip).dot(best.left);
  for (double slope = s0 - 0.02; slope <= s0 + 0.02 + 1e-9; slope += 0.002) {
    for (double offset = o0 - 1; offset <= o0 + 1 + 1e-9; offset += 0.25) consider(slope, offset);
  }
  return best;
}

// The profile down the midline: heights every kStep mm from kProfileStart (above the tip,
// negative) on, ending where the scan does.
constexpr double kStep = 0.5, kProfileStart = -10, kProfileEnd = 130;

struct Profile {
  std::vector<double> height;
  double t(size_t i) const { return kProfileStart + kStep * static_cast<double>(i); }
  size_t index(double t) const {
    const double i = std::round((t - kProfileStart) / kStep);
    return static_cast<size_t>(std::clamp(i, 0.0, static_cast<double>(height.size() - 1)));
  }
};

Profile profile_of(const HeightMap& map, const cv::Mat1f& relief, const Midline& midline) {
  Profile p;
  for (double t = kProfileStart; t <= kProfileEnd; t += kStep) {
    const float h = map.at(relief, midline.at(-t, 0));
    if (std::isnan(h)) {
      if (t > 0) break;  // the scan's edge below the nose
      p.height.push_back(p.height.empty() ? -1e9 : p.height.back());
      continue;
    }
    p.height.push_back(h);
  }
  return p;
}

struct Extreme {
  size_t index = 0;
  double prominence = 0;
};

// The first local maximum of `h` in [from, to] standing out by at least `min_prominence` on
// both sides: on the left down to the lowest point since `from`, on the right down to the
// lowest point before the profile rises above it again (or ends).
std::optional<Extreme> first_prominent_max(const std::vector<double>& h, size_t from, size_t to, double min_prominence) {
  to = std::min(to, h.size() - 1);
  for (size_t i = std::max<size_t>(from, 1); i + 1 <= to && i + 1 < h.size(); ++i) {
    if (!(h[i] >= h[i - 1] && h[i] > h[i + 1])) continue;
    double left = h[i];
    for (size_t j = from; j < i; ++j) left = std::min(left, h[j]);
    double right = h[i];
    for (size_t j = i + 1; j < h.size() && h[j] <= h[i]; ++j) right = std::min(right, h[j]);
    const double prominence = std::min(h[i] - left, h[i] - right);
    if (prominence >= min_prominence) return Extreme{i, prominence};
  }
  return std::nullopt;
}

size_t lowest_between(const std::vector<double>& h, size_t from, size_t to) {
  size_t best = from;
  for (size_t i = from; i <= to && i < h.size(); ++i) {
    if (h[i] < h[best]) best = i;
  }
  return best;
}

double confidence_of(double measure, double full) { return std::clamp(measure / full, 0.0, 1.0); }

// 1 for cells at least `margin_mm` inside the scan's edge whose surface faces within about
// 60 degrees of forward, else 0.
cv::Mat1f searchable_cells(const HeightMap& map, double margin_mm) {
  const cv::Mat1f& h = map.smooth;
  cv::Mat1b inside(h.size(), uchar{0});
  for (int r = 0; r < h.rows; ++r) {
    for (int c = 0; c < h.cols; ++c) inside(r, c) = std::isnan(h(r, c)) ? 0 : 255;
  }
  const int k = 2 * static_cast<int>(std::ceil(margin_mm / map.cell)) + 1;
  cv::erode(inside, inside, cv::getStructuringElement(cv::MORPH_ELLIPSE, {k, k}), {-1, -1}, 1, cv::BORDER_CONSTANT, 0);
  cv::Mat1f out(h.size(), 0.0f);
  for (int r = 1; r + 1 < h.rows; ++r) {
    for (int c = 1; c + 1 < h.cols; ++c) {
      const float dx = (h(r, c + 1) - h(r, c - 1)) / static_cast<float>(2 * map.cell);
      const float dy = (h(r + 1, c) - h(r - 1, c)) / static_cast<float>(2 * map.cell);
      if (inside(r, c) && dx * dx + dy * dy < 1.7f * 1.7f) out(r, c) = 1;
    }
  }
  return out;
}

struct Hollow {
  Eigen::Vector2d xy;
  double depth = 0;  // how far below its surroundings (mm, positive)
};

// The deepest point of the fine relief over a region in midline coordinates (along the line,
// across it), sampled every half millimetre.
// `searchable`: 1 where a hollow may be looked for, 0 near the scan's edge and on its steep
// sides, where the relief falls away with the surface and every point looks like a hollow.
std::optional<Hollow> deepest_hollow(const HeightMap& map, const cv::Mat1f& relief, const cv::Mat1f& searchable,
                                     const Midline& midline, double along0, double along1, double across0, double across1) {
  std::optional<Hollow> best;
  const double step = 0.5;
  for (double along = std::min(along0, along1); along <= std::max(along0, along1); along += step) {
    for (double across = std::min(across0, across1); across <= std::max(across0, across1); across += step) {
      const Eigen::Vector2d xy = midline.at(along, across);
      if (!(map.at(searchable, xy) > 0.99f)) continue;
      const float d = map.at(relief, xy);
      if (std::isnan(d)) continue;
      if (!best || -d > best->depth) best = Hollow{xy, -static_cast<double>(d)};
    }
  }
  return best;
}

}  // namespace

const std::array<std::string_view, kFaceLandmarkCount>& face_landmark_names() {
  static const std::array<std::string_view, kFaceLandmarkCount> names = {
      "nose_tip",          "subnasale",          "upper_lip",      "stomion",         "lower_lip",      "chin",
      "mouth_corner_left", "mouth_corner_right", "eye_inner_left", "eye_inner_right", "eye_outer_left", "eye_outer_right"};
  return names;
}

std::optional<FaceLandmark> face_landmark_from_name(std::string_view name) {
  const auto& names = face_landmark_names();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<FaceLandmark>(i);
  }
  return std::nullopt;
}

Eigen::Vector3d nose_tip_of(const TriangleMesh& surface, const Eigen::Vector3d& forward) {
  constexpr size_t kSamples = 3000;
  constexpr double kAround = 35;
  const size_t step = std::max<size_t>(1, surface.positions.size() / kSamples);
  std::vector<Eigen::Vector3d> s;
  for (size_t i = 0; i < surface.positions.size(); i += step) s.push_back(surface.positions[i].cast<double>());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : s) centroid += p;
  centroid /= static_cast<double>(s.size());
  const auto lateral = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d d = p - centroid;
    return (d - d.dot(forward) * forward).norm();
  };
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Vector3d tip = s.front();
  for (const Eigen::Vector3d& p : s) {
    if (lateral(p) > 45) continue;
    double sum = 0;
    size_t n = 0;
    for (const Eigen::Vector3d& q : s) {
      if ((q - p).squaredNorm() > kAround * kAround) continue;
      sum += q.dot(forward);
      ++n;
    }
    // Points at the scan's rim have half a neighbourhood; ask for most of one.
    if (n < 20) continue;
    const double protrusion = p.dot(forward) - sum / static_cast<double>(n);
    if (protrusion > best) best = protrusion, tip = p;
  }
  return tip;
}

Result<ScanLandmarks> find_face_landmarks(const TriangleMesh& surface, const FaceFrame& frame, const LandmarkOptions& o) {
  if (surface.positions.size() < 100 || surface.triangles.empty()) {
    return make_error("face landmarks: the scanned surface has too few points to find a face on");
  }
  if (!(o.cell_mm > 0 && o.half_width_mm > 0 && o.above_mm > 0 && o.below_mm > 0)) {
    return make_error("face landmarks: the height map's cell and extent must be positive");
  }
  const Eigen::Vector3d ez = frame.forward.normalized();
  Eigen::Vector3d ey = frame.up - frame.up.dot(ez) * ez;
  if (!ez.allFinite() || ey.norm() < 1e-6) return make_error("face landmarks: the face's up is parallel to its forward direction");
  ey.normalize();
  const Eigen::Vector3d ex = ey.cross(ez);  // the patient's left

  const Eigen::Vector3d first_tip = nose_tip_of(surface, ez);
  auto map = height_map(surface, first_tip, ex, ey, ez, o);
  if (!map) return map.error();

  ScanLandmarks out;
  out.height = map->smooth;
  out.cell_mm = map->cell, out.x0_mm = map->x0, out.y0_mm = map->y0;
  out.map_origin = first_tip, out.across = ex, out.up = ey, out.forward = ez;
  // The nose tip: the most forward point of the map within 8 mm of the first estimate.
  Eigen::Vector2d tip = Eigen::Vector2d::Zero();
  {
    float best = -std::numeric_limits<float>::infinity();
    for (double y = -8; y <= 8; y += 0.5) {
      for (double x = -8; x <= 8; x += 0.5) {
        if (x * x + y * y > 64) continue;
        const float h = map->at(map->smooth, {x, y});
        if (!std::isnan(h) && h > best) best = h, tip = {x, y};
      }
    }
    if (!std::isfinite(best)) return out;  // no surface in front of the nose: no face to find
  }
  const Midline midline = find_midline(*map, tip);
  if (!std::isfinite(midline.asymmetry_mm)) return out;
  out.asymmetry_mm = midline.asymmetry_mm;
  out.midline_normal = (midline.left.x() * ex + midline.left.y() * ey).normalized();
  // The tip stands out from the face around it: 10 mm over a 15 mm smoothing is a clear nose.
  {
    const cv::Mat1f wide = masked_smoothing(map->smooth, 15 / o.cell_mm);
    const double protrusion = map->at(map->smooth, tip) - map->at(wide, tip);
    out[FaceLandmark::nose_tip] = {true, map->point(midline.through), confidence_of(protrusion, 10)};
  }

  // Down the midline: subnasale, lips, stomion, chin, as the extremes of the fine relief (the
  // height less a local plane), which a tilt of the face toward or away from the projector
  // leaves alone: the heights themselves fall away below the nose on a face seen from below,
  // and the upper lip then stands out from nothing.
  const cv::Mat1f relief = relief_of(map->smooth, o.relief_mm / o.cell_mm);
  const Profile profile = profile_of(*map, relief, midline);
  const auto& h = profile.height;
  const size_t i_tip = profile.index(0);
  const auto place = [&](size_t i) { return map->point(midline.at(-profile.t(i), 0)); };
  double nose_to_mouth = 34.5;  // an adult's, until the stomion is found
  std::optional<size_t> i_lower;
  if (auto upper = first_prominent_max(h, profile.index(6), profile.index(60), 0.3)) {
    const size_t sn = lowest_between(h, i_tip, upper->index);
    out[FaceLandmark::upper_lip] = {true, place(upper->index), confidence_of(upper->prominence, 1.5)};
    out[FaceLandmark::subnasale] = {true, place(sn), confidence_of(h[upper->index] - h[sn], 1.5)};
    if (auto lower = first_prominent_max(h, upper->index + 4, upper->index + 50, 0.3)) {
      const size_t st = lowest_between(h, upper->index, lower->index);
      out[FaceLandmark::lower_lip] = {true, place(lower->index), confidence_of(lower->prominence, 1.5)};
      out[FaceLandmark::stomion] = {true, place(st), confidence_of(std::min(h[upper->index], h[lower->index]) - h[st], 1.0)};
      nose_to_mouth = profile.t(st);
      i_lower = lower->index;
    }
  }
  if (i_lower) {
    // The chin is broader than the lips: its relief is taken over twice the scale.
    const cv::Mat1f broad = relief_of(map->smooth, 2 * o.relief_mm / o.cell_mm);
    const Profile chin_profile = profile_of(*map, broad, midline);
    if (auto chin = first_prominent_max(chin_profile.height, *i_lower + 10, *i_lower + 100, 0.3)) {
      out[FaceLandmark::chin] = {true, place(chin->index), confidence_of(chin->prominence, 2.0)};
    }
  }

  // The hollows: canthi and commissures, in windows scaled by the nose-to-mouth distance.
  const double s = nose_to_mouth;
  const cv::Mat1f searchable = searchable_cells(*map, 2 * o.relief_mm);
  const auto hollow = [&](FaceLandmark which, double along0, double along1, double across0, double across1) -> std::optional<Hollow> {
    auto found = deepest_hollow(*map, relief, searchable, midline, along0, along1, across0, across1);
    // Less than a fifth of a millimetre below its surroundings is no hollow.
    if (!found || found->depth < 0.2) return std::nullopt;
    out[which] = {true, map->point(found->xy), confidence_of(found->depth, 1.0)};
    return found;
  };
  const auto midline_coords = [&](const Eigen::Vector2d& xy) {
    const Eigen::Vector2d d = xy - midline.through;
    return Eigen::Vector2d(d.dot(midline.up), d.dot(midline.left));
  };
  for (const double side : {+1.0, -1.0}) {
    const bool left = side > 0;
    const double mouth_along = -nose_to_mouth;
    hollow(left ? FaceLandmark::mouth_corner_left : FaceLandmark::mouth_corner_right, mouth_along - 0.2 * s, mouth_along + 0.2 * s,
           side * 0.3 * s, side * 1.2 * s);
    if (auto inner = hollow(left ? FaceLandmark::eye_inner_left : FaceLandmark::eye_inner_right, 0.4 * s, 1.6 * s, side * 0.12 * s,
                            side * 1.2 * s)) {
      const Eigen::Vector2d at = midline_coords(inner->xy);
      hollow(left ? FaceLandmark::eye_outer_left : FaceLandmark::eye_outer_right, at.x() - 8, at.x() + 8, at.y() + side * 14,
             at.y() + side * 40);
    }
  }
  return out;
}

}  // namespace touchshell::render
