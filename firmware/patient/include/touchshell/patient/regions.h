#pragma once
// The face's regions (forehead, chin, eyes, cheeks, nose, lips, ears) and how a touch finds
// its region in constant time: each region is defined on the content, in the default head's
// face coordinates (x toward the patient's own left, y up, mm along the surface; see
// render/head_generator.h), and baked into the lookup table's region channel, so that a touch
// at a projector pixel reads its region from the table.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "touchshell/core/lookup_table.h"
#include "touchshell/core/result.h"
#include "touchshell/render/head_content.h"

namespace touchshell::patient {

// The values stored in the table's region byte (0: none).
enum class Region : uint8_t { none = 0, forehead, chin, eye_left, eye_right, cheek_left, cheek_right, nose, lip_upper, lip_lower, ear_left, ear_right };
inline constexpr int kRegionCount = 12;

// "forehead", "left cheek", ... (the patient's left); for lines and logs.
const char* region_name(Region region);
// "forehead", "cheek_left", ...: the identifier in settings and the API.
const char* region_id(Region region);
std::optional<Region> region_from_id(const std::string& id);
// Which side of the patient a region is on: -1 right, +1 left, 0 the midline.
int region_side(Region region);

// Which side of the patient a face point is on, from its face x: +1 left, -1 right, 0 within
// `midline_mm` of the midline. Midline regions (forehead, nose, lips, chin) have two sides
// too, and a hemisensory loss follows the side, not the region. Pure.
int side_at_face(double x_mm, double midline_mm);

// The region at face coordinates (x, y) of the default head's layout. Pure.
Region region_at_face(double x_mm, double y_mm);

// How far inside its region a face point is, at least: the largest radius, up to
// `limit_mm`, at which every point of a circle around it has the same region (sampled every
// 15 degrees and every 0.5 mm). For the "touches at least 5 mm inside a region" count.
double depth_inside_region(double x_mm, double y_mm, double limit_mm);

// Face coordinates of a GFX3 point on the fitted skin: the closest skin point's texture
// position, mapped back through the default head's layout. Empty farther than
// `max_distance_mm` from the skin.
class FaceLocator {
 public:
  static Result<FaceLocator> create(const render::HeadContent& fitted_content);
  FaceLocator(FaceLocator&&) noexcept;
  FaceLocator& operator=(FaceLocator&&) noexcept;
  ~FaceLocator();
  std::optional<Eigen::Vector2d> face_point(const Eigen::Vector3f& gfx3, float max_distance_mm = 8) const;
  Region region(const Eigen::Vector3f& gfx3) const;

 private:
  struct Impl;
  explicit FaceLocator(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The table with every camera and projector entry's region set from its surface point. The
// rest of the table is unchanged.
Result<LookupTable> with_regions(const LookupTable& table, const FaceLocator& locator);

struct RegionCounts {
  std::array<size_t, kRegionCount> projector_pixels{};  // per region value
};
RegionCounts count_regions(const LookupTable& table);

}  // namespace touchshell::patient
