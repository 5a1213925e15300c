#pragma once
// Calibration against the simulator's truth (evaluation side: sim boards only).

#include <string>
#include <vector>

#include "touchshell/calib/camera_files.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/calib/patterns.h"
#include "touchshell/core/mesh.h"

#include <map>
#include "touchshell/sim/truth.h"

namespace touchshell::eval {

struct CameraError {
  std::string name;
  double focal_error_pct = 0;           // the larger of fx and fy, relative to the truth
  double principal_point_error_px = 0;  // distance to the true principal point
  // The pose relative to camera 0 (GFX3), against the true relative pose. Camera 0: zero.
  double rotation_error_deg = 0;
  double translation_error_mm = 0;
};

struct ScanError {
  // Circles whose whole disk lands on the shell and is in view, not occluded, in >= 2
  // cameras. A circle cut by an edge of the shell or by an occluding contour is not seen as a
  // circle, and its centroid would be biased: a decoder is right to reject it.
  int circles_on_shell_seen_by_2 = 0;
  int circles_reliable_of_those = 0;
  // The looser count: circles whose centre alone lands on the shell and is seen by >= 2.
  int centre_seen_by_2 = 0, centre_seen_by_2_reliable = 0;
  // Reliable circles whose point, seen through the true projector, lies more than half a
  // pitch from the circle it was named for: it belongs to another circle.
  int wrong_ids = 0;
  double surface_mean_mm = 0, surface_p95_mm = 0;  // dense surface to the true shell
};

// `points`: reliable circle ID -> GFX3; `surface`: the dense surface in GFX3.
ScanError scan_errors(const calib::CircleGrid& grid, const std::map<int, Eigen::Vector3d>& points,
                      const TriangleMesh& surface, const sim::Truth& truth);

struct ProjectorError {
  double focal_error_pct = 0;    // the larger of fx and fy, relative to the truth
  double principal_point_error_px = 0;
  double position_error_mm = 0;  // the projector's centre in GFX3
  double rotation_error_deg = 0;
};
ProjectorError projector_errors(const CameraModel& model, const Rigid3d& projector_from_gfx3, const sim::Truth& truth);

struct LutError {
  // Covered camera pixels: the true camera ray meets the true shell, and the true
  // projector's pixel there is compared with the table's PRO2.
  double cam_to_pro_median_px = 0, cam_to_pro_p95_px = 0;
  size_t cam_to_pro_samples = 0;
  // Covered projector pixels (every second one each way): the table's GFX3 against the
  // nearest point of the true shell.
  double pro_to_gfx_mean_mm = 0, pro_to_gfx_p95_mm = 0;
  size_t pro_to_gfx_samples = 0;
};
LutError lut_errors(const LookupTable& lut, const sim::Truth& truth);

// The lookup table of a perfect calibration: the true cameras, projector and shell, for
// measuring sensing (or anything that stands on the table) without calibration's errors.
Result<LookupTable> true_lookup_table(const sim::Truth& truth, const std::string& board_id);

// Matches cameras by name. An estimated camera with no true counterpart is an error.
Result<std::vector<CameraError>> camera_errors(const std::vector<calib::CameraFileEntry>& estimated,
                                               const sim::Truth& truth);

}  // namespace touchshell::eval
