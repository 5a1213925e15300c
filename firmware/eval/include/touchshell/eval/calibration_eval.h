#pragma once
// Calibration against the simulator's truth (evaluation side: sim boards only).

#include <string>
#include <vector>

#include "touchshell/calib/camera_files.h"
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

// Matches cameras by name. An estimated camera with no true counterpart is an error.
Result<std::vector<CameraError>> camera_errors(const std::vector<calib::CameraFileEntry>& estimated,
                                               const sim::Truth& truth);

}  // namespace touchshell::eval
