#include "touchshell/patient/regions.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

#include "touchshell/core/ray_caster.h"
#include "touchshell/render/head_generator.h"

namespace touchshell::patient {

namespace {
struct RegionInfo {
  Region region;
  const char* id;
  const char* name;
  int side;
};
constexpr RegionInfo kRegions[] = {
    {Region::none, "none", "nowhere", 0},
    {Region::forehead, "forehead", "forehead", 0},
    {Region::chin, "chin", "chin", 0},
    {Region::eye_left, "eye_left", "left eye", 1},
    {Region::eye_right, "eye_right", "right eye", -1},
    {Region::cheek_left, "cheek_left", "left cheek", 1},
    {Region::cheek_right, "cheek_right", "right cheek", -1},
    {Region::nose, "nose", "nose", 0},
    {Region::lip_upper, "lip_upper", "upper lip", 0},
    {Region::lip_lower, "lip_lower", "lower lip", 0},
    {Region::ear_left, "ear_left", "left ear", 1},
    {Region::ear_right, "ear_right", "right ear", -1},
};
const RegionInfo& info(Region r) {
  const auto i = static_cast<size_t>(r);
  return i < std::size(kRegions) ? kRegions[i] : kRegions[0];
}
}  // namespace

const char* region_name(Region r) { return info(r).name; }
const char* region_id(Region r) { return info(r).id; }
int region_side(Region r) { return info(r).side; }
int side_at_face(double x, double midline_mm) { return x > midline_mm ? 1 : x < -midline_mm ? -1 : 0; }
std::optional<Region> region_from_id(const std::string& id) {
  for (const RegionInfo& r : kRegions) {
    if (id == r.id) return r.region;
  }
  return std::nullopt;
}

Region region_at_face(double x, double y) {
  const render::FaceLayout& L = render::default_face_layout();
  const double ym = L.mouth_y;
  const auto in_ellipse = [](double dx, double dy, double rx, double ry) { return (dx / rx) * (dx / rx) + (dy / ry) * (dy / ry) <= 1; };
  // The eyes with their lids; then the lips; the nose; the chin; the forehead; the cheeks.
  if (in_ellipse(x - L.eye_x, y, 20, 11)) return Region::eye_left;
  if (in_ellipse(x + L.eye_x, y, 20, 11)) return Region::eye_right;
  if (std::abs(x) < L.mouth_half_width + 3) {
    if (y >= ym && y < ym + 12) return Region::lip_upper;
    if (y < ym && y >= ym - 13) return Region::lip_lower;
  }
  const double nose_half_width = 11 + 9 * std::clamp((-5 - y) / 50, 0.0, 1.0);  // wider toward its wings
  if (y <= -5 && y >= -56 && std::abs(x) < nose_half_width) return Region::nose;
  if (y < ym - 13 && y >= -128 && std::abs(x) < 38) return Region::chin;
  if (y >= 12 && y <= 95 && std::abs(x) < 75) return Region::forehead;
  if (y < 12 && y >= -105 && std::abs(x) < 100) return x > 0 ? Region::cheek_left : Region::cheek_right;
  return Region::none;  // the default head has no ears; the sides and the top are unassigned
}

double depth_inside_region(double x, double y, double limit) {
  const Region here = region_at_face(x, y);
  for (double r = 0.5; r <= limit + 1e-9; r += 0.5) {
    for (int k = 0; k < 24; ++k) {
      const double a = 2 * std::numbers::pi * k / 24;
      if (region_at_face(x + r * std::cos(a), y + r * std::sin(a)) != here) return r - 0.5;
    }
  }
  return limit;
}

struct FaceLocator::Impl {
  TriangleMesh skin;
  std::vector<Eigen::Vector2f> uvs;
  RayCaster caster;
};

FaceLocator::FaceLocator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FaceLocator::FaceLocator(FaceLocator&&) noexcept = default;
FaceLocator& FaceLocator::operator=(FaceLocator&&) noexcept = default;
FaceLocator::~FaceLocator() = default;

Result<FaceLocator> FaceLocator::create(const render::HeadContent& content) {
  TriangleMesh skin = render::skin_mesh(content);
  if (skin.triangles.empty()) return make_error("regions: the content has no skin");
  std::vector<Eigen::Vector2f> uvs;
  for (const render::ContentPart& p : content.parts) {
    if (p.name == render::kSkinPart) uvs = p.uvs;
  }
  auto caster = RayCaster::create(skin);
  if (!caster) return caster.error();
  return FaceLocator(std::unique_ptr<Impl>(new Impl{std::move(skin), std::move(uvs), std::move(*caster)}));
}

std::optional<Eigen::Vector2d> FaceLocator::face_point(const Eigen::Vector3f& gfx3, float max_distance_mm) const {
  const ClosestPoint c = impl_->caster.closest_point(gfx3, max_distance_mm);
  if (!c.found) return std::nullopt;
  // The closest point's barycentrics in its triangle, then its texture position.
  const Triangle& t = impl_->skin.triangles[c.triangle];
  const Eigen::Vector3f a = impl_->skin.positions[t[0]], b = impl_->skin.positions[t[1]], e = impl_->skin.positions[t[2]];
  const Eigen::Vector3f v0 = b - a, v1 = e - a, v2 = c.point - a;
  const float d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
  const float den = d00 * d11 - d01 * d01;
  Eigen::Vector2f uv = impl_->uvs[t[0]];
  if (std::abs(den) > 1e-12f) {
    const float v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
    uv = (1 - v - w) * impl_->uvs[t[0]] + v * impl_->uvs[t[1]] + w * impl_->uvs[t[2]];
  }
  const render::FaceLayout& L = render::default_face_layout();
  return Eigen::Vector2d(L.x_min + uv.x() * (L.x_max - L.x_min), L.y_max - uv.y() * (L.y_max - L.y_min));
}

Region FaceLocator::region(const Eigen::Vector3f& gfx3) const {
  const auto f = face_point(gfx3);
  return f ? region_at_face(f->x(), f->y()) : Region::none;
}

Result<LookupTable> with_regions(const LookupTable& table, const FaceLocator& locator) {
  LutContents c;
  const ImageSize p = table.projector_size();
  c.projector = p;
  c.board_id = table.board_id();
  c.calibration_id = table.calibration_id();
  // Projector pixels: a region per 2 x 2 block from its first entry (a region's edge then
  // sits within a projector pixel, a fifth of a millimetre on the face), then every entry.
  const int bw = (p.width + 1) / 2, bh = (p.height + 1) / 2;
  std::vector<uint8_t> block(static_cast<size_t>(bw) * static_cast<size_t>(bh), 0);
  for (int by = 0; by < bh; ++by) {
    for (int bx = 0; bx < bw; ++bx) {
      for (int k = 0; k < 4; ++k) {
        const auto s = table.projector(2 * bx + k % 2, 2 * by + k / 2);
        if (!s) continue;
        block[static_cast<size_t>(by) * bw + bx] = static_cast<uint8_t>(locator.region(s->gfx3));
        break;
      }
    }
  }
  const auto region_at_pro2 = [&](int x, int y) -> uint8_t {
    if (x < 0 || y < 0 || x >= p.width || y >= p.height) return 0;
    return block[static_cast<size_t>(y / 2) * bw + x / 2];
  };
  for (int y = 0; y < p.height; ++y) {
    for (int x = 0; x < p.width; ++x) {
      auto s = table.projector(x, y);
      if (!s) continue;
      s->region = region_at_pro2(x, y);
      c.projector_samples.emplace_back(static_cast<uint32_t>(y * p.width + x), *s);
    }
  }
  // Camera pixels take the region of the projector pixel that lights their point.
  for (int cam = 0; cam < table.camera_count(); ++cam) {
    const ImageSize s = table.camera_size(cam);
    c.cameras.push_back(s);
    c.camera_samples.emplace_back();
    for (int y = 0; y < s.height; ++y) {
      for (int x = 0; x < s.width; ++x) {
        auto e = table.camera(cam, x, y);
        if (!e) continue;
        e->region = region_at_pro2(static_cast<int>(std::floor(e->pro2.x() + 0.5f)), static_cast<int>(std::floor(e->pro2.y() + 0.5f)));
        c.camera_samples.back().emplace_back(static_cast<uint32_t>(y * s.width + x), *e);
      }
    }
  }
  auto out = LookupTable::assemble(c);
  if (!out) return make_error(fmt::format("regions: cannot rebuild the table: {}", out.error().message));
  return out;
}

RegionCounts count_regions(const LookupTable& table) {
  RegionCounts counts;
  const ImageSize p = table.projector_size();
  for (int y = 0; y < p.height; ++y) {
    for (int x = 0; x < p.width; ++x) {
      if (const auto s = table.projector(x, y); s && s->region < kRegionCount) ++counts.projector_pixels[s->region];
    }
  }
  return counts;
}

}  // namespace touchshell::patient
