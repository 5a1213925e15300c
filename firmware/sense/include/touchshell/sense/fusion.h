#pragma once
// From camera blobs to touches: each blob is carried into projector space through the lookup
// table, and the cameras' contours are fused by agreement and viewing confidence, as the
// paper does (docs/sensing.md). Pure.

#include <Eigen/Core>
#include <array>
#include <vector>

#include "touchshell/core/lookup_table.h"
#include "touchshell/sense/camera_to_projector.h"
#include "touchshell/sense/segmentation.h"

namespace touchshell::sense {

// Contours live on the projector's pixels divided by `scale`: coarse enough to be cheap,
// fine enough for a fingertip (4: a 480 x 270 grid, cells of about 0.7 mm on the sim shell).
struct ProjectorGrid {
  int scale = 4;
  int width = 0, height = 0;
  static ProjectorGrid for_table(const LookupTable& lut, int scale);
};

struct ProjectedBlob {
  int camera = 0;
  std::vector<uint32_t> cells;   // sorted, unique: y * grid.width + x
  cv::Rect cell_box;             // the cells' bounding box
  Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();  // brightness-weighted, full projector pixels
  double confidence = 0;         // the table's viewing confidence, brightness-weighted
  double sum_dn = 0, peak_dn = 0, area_px = 0;
  double peak_ratio = 0;         // peak above the background, over the background there
  double spread_mm = 0;          // the glow's width on the surface (weighted sd of its points)
  int pixels_mapped = 0, pixels_unmapped = 0;
};

// Empty when none of the blob's pixels has a table entry. `pixels` is the table's camera
// `camera` as a grid (CameraToProjector::of(lut, camera)).
std::optional<ProjectedBlob> project_blob(const Blob& blob, int camera, const CameraToProjector& pixels, const LookupTable& lut,
                                          const ProjectorGrid& grid);

struct FusionOptions {
  // agreement_weight[c]: what an area where c cameras agree counts for (index 0 unused).
  // Normalised by the largest, so that all of a contour agreed by the most-weighted count
  // gives an agreement of 1.
  std::array<double, kMaxLutCameras + 1> agreement_weight{0, 0.25, 0.75, 1, 1, 1, 1, 1, 1};
  // Accepted when agreement + reliability reaches this (each is 0..1).
  double min_confidence = 0.9;
  // And when at least this many cameras agree, where the table says that many see the point
  // (fewer where fewer see it).
  int min_cameras = 2;
  // Blobs of different cameras whose points on the surface lie within this distance are
  // one candidate (one blob per camera). Under the distance between two fingertips (about
  // 15 mm and more), over how far one contact's cameras disagree (docs/sensing.md).
  double join_mm = 12;
  // Contact couples the finger's light into the shell, hovering does not: a touch's peak
  // must stand this many times the background there (its cameras' weighted mean). Over the
  // 617 targets of `touchshell eval touch` on the sim head a contact gave 2.38 to 4.44 (the
  // lowest in the eye sockets), a finger 5 mm above at most 1.88, 2 mm above 2.16 to 2.65
  // (so mostly taken as a touch); docs/sensing.md. 0 turns the test off. The cameras must
  // not saturate.
  double min_peak_ratio = 2.1;
  // Hysteresis: a touch already down stays down while its ratio is at least this (a finger
  // pressing lightly as it drags), though a new touch needs min_peak_ratio. Above
  // min_peak_ratio it counts as min_peak_ratio.
  double keep_peak_ratio = 1.95;
  // A finger in contact is at one surface point for every camera; a finger above the shell
  // whose light reaches it along each camera's line of sight lands at different points
  // (parallax). A touch whose cameras' points spread further than this from the fused point
  // is rejected as a hover. 0 turns the test off. The simulator draws a hovering finger's
  // light at the surface point under it, so there it never fires: measured contacts spread
  // up to about 1 mm (docs/sensing.md).
  double max_disparity_mm = 12.0;
  Status check() const;
};

struct Touch {
  Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  uint8_t region = 0;
  double area_mm2 = 0;  // of the fused contour, on the surface
  double agreement = 0, reliability = 0, confidence = 0;
  double peak_ratio = 0;  // see FusionOptions::min_peak_ratio
  double disparity_mm = 0;  // the farthest camera's point from the fused one, on the surface
  double spread_mm = 0;     // the glow's width on the surface, the cameras' weighted mean
  bool hover = false;     // rejected for a peak too faint for contact, or for disparity
  bool disparity_hover = false;  // rejected for disparity
  bool can_continue = false;     // rejected, but may continue a touch that is down (keep_peak_ratio)
  std::vector<int> cameras;  // whose blobs make the touch
};

struct Fusion {
  std::vector<Touch> touches;   // accepted, most confident first
  std::vector<Touch> rejected;  // below min_confidence, or hovering
};

Result<Fusion> fuse(const std::vector<ProjectedBlob>& blobs, const LookupTable& lut, const ProjectorGrid& grid,
                    const FusionOptions& options);

}  // namespace touchshell::sense
