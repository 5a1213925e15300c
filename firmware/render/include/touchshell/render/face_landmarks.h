#pragma once
// A face's landmarks found on the scanned shell from its surface alone (docs/rendering.md,
// "Landmarks on the scan"). No learned model: a 3D landmark network is not available
// offline, so it is geometry.
//
// 1. The nose tip: the point near the middle of the scan that stands out furthest forward
//    from its surroundings.
// 2. A height map of the face seen from in front (along the face frame's forward), 1 mm a
//    cell, about the nose tip.
// 3. The midline: the line through the nose tip about which the height map is most nearly
//    mirror-symmetric (a left-right tilt of the head's depth is allowed for, since the
//    projector need not look at the face square on).
// 4. Along the midline below the nose, the fine relief's extremes in order (see 5): subnasale
//    (the deepest point under the nose), upper lip (forward), stomion (back, between the lips),
//    lower lip (forward), chin (forward, past the hollow under the lip).
// 5. The eye corners and the mouth's corners are small hollows of the surface (the canthi,
//    the commissures): minima of the fine relief (the height less a local plane fitted with
//    6 mm Gaussian weights) in windows scaled by the face's own nose-to-mouth distance.
//
// Each landmark carries a confidence in 0..1 from how clearly the surface shows it (how deep
// the hollow, how far the extreme stands out); a landmark the surface does not show is left
// unfound, not guessed.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string_view>

#include <opencv2/core.hpp>

#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell::render {

struct FaceFrame {
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();  // the face looks this way, in the scan's frame
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY();
};

// "left" and "right" are the patient's own.
enum class FaceLandmark {
  nose_tip,
  subnasale,
  upper_lip,
  stomion,
  lower_lip,
  chin,
  mouth_corner_left,
  mouth_corner_right,
  eye_inner_left,
  eye_inner_right,
  eye_outer_left,
  eye_outer_right,
};
inline constexpr size_t kFaceLandmarkCount = 12;
// Snake-case names in the enum's order ("nose_tip", "mouth_corner_left", ...).
const std::array<std::string_view, kFaceLandmarkCount>& face_landmark_names();
std::optional<FaceLandmark> face_landmark_from_name(std::string_view name);

struct FoundLandmark {
  bool found = false;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // on the scan, in its frame
  double confidence = 0;                               // 0..1
};

struct ScanLandmarks {
  std::array<FoundLandmark, kFaceLandmarkCount> points;
  // The face's midline plane: through the nose tip, its normal toward the patient's left.
  Eigen::Vector3d midline_normal = Eigen::Vector3d::UnitX();
  double asymmetry_mm = 0;  // RMS left-right height difference about the plane, tilt removed

  // The height map they were found on, for a picture: heights along `forward` (mm, NaN where
  // no surface lies in front), cell (c, r) in front of map_origin + (x0 + c cell) across +
  // (y0 - r cell) up; `across` is toward the patient's left.
  cv::Mat1f height;
  double cell_mm = 1, x0_mm = 0, y0_mm = 0;
  Eigen::Vector3d map_origin = Eigen::Vector3d::Zero(), across = Eigen::Vector3d::UnitX(), up = Eigen::Vector3d::UnitY(),
                  forward = Eigen::Vector3d::UnitZ();

  const FoundLandmark& operator[](FaceLandmark l) const { return points[static_cast<size_t>(l)]; }
  FoundLandmark& operator[](FaceLandmark l) { return points[static_cast<size_t>(l)]; }
};

struct LandmarkOptions {
  double cell_mm = 1.0;
  // The height map's extent about the nose tip, across and along the face.
  double half_width_mm = 100, above_mm = 100, below_mm = 130;
  double smoothing_mm = 1.5;  // the scan's noise is smoothed away at this scale (Gaussian sigma)
  double relief_mm = 6;       // the fine relief: the height less a local plane fitted with Gaussian weights of this sigma
};

// The nose tip alone (step 1): the scan point within 45 mm of the scan's centre, across
// `forward`, that stands out furthest forward from the scan within 35 mm of it. The most
// forward point alone is often the forehead or the chin when the projector looks up or down.
Eigen::Vector3d nose_tip_of(const TriangleMesh& surface, const Eigen::Vector3d& forward);

// `surface` in any frame (GFX3 for a calibration's surface.ply) with `frame` in the same.
// Pure: no I/O. An error when the surface is too small or the frame degenerate; a face the
// surface does not show yields landmarks left unfound, not an error.
Result<ScanLandmarks> find_face_landmarks(const TriangleMesh& surface, const FaceFrame& frame,
                                          const LandmarkOptions& options = {});

}  // namespace touchshell::render
