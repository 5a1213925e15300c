#pragma once
// Fitting head content to the calibrated shell, so that the face sits on the scanned surface
// instead of floating in front of or behind it (docs/rendering.md, "Fitting content").
//
// 1. Orientation: the content faces where the projector looks (a rear projector sits
//    behind the face, looking out through it) and its up is the projector image's up.
// 2. Landmarks: the scan's are found (face_landmarks.h). If six or more that the content also
//    has agree with one similarity (to within 35 mm; every four-landmark subset is tried and
//    the rest are left out as found in the wrong place), that similarity places the content,
//    if it turns the face less than about 30 degrees from the projector's orientation; else
//    the content's nose tip goes onto the scan's.
// 3. ICP: the similarity (rotation, translation, one scale) refined by point-to-plane
//    iterated closest points between the scan and the content's skin, the landmarks pulling
//    toward their scan places with a tenth of the surface's weight.
// 4. Warp: first a smooth displacement (a 3D thin-plate spline) that takes each content
//    landmark onto the scan's, so that the painted features land on the shell's own; then
//    every vertex of every part moves along the ray from the head's centre by the distance
//    between the content's skin and the scan on that ray, so the skin lands on the scan
//    exactly and the eyes, mouth and tongue keep their place against it. Where the scan has
//    no surface (outside what was calibrated) the warp is carried on smoothly from the
//    neighbours. Morph targets are warped the same way, so a blendshape slides over the
//    shell too.

#include "touchshell/core/mesh.h"
#include "touchshell/core/rigid_transform.h"
#include "touchshell/render/face_landmarks.h"
#include "touchshell/render/head_content.h"

namespace touchshell::render {

// The projector's optical axis and its image's up, in GFX3.
FaceFrame face_frame_from_projector(const Rigid3d& projector_from_gfx3);

struct FitOptions {
  int icp_rounds = 15;
  size_t icp_samples = 4000;    // scan vertices paired per round
  double max_pair_mm = 25;      // pairs further apart are left out (parts of the scan the content lacks)
  double min_scale = 0.5, max_scale = 2.0;
  int fill_rounds = 200;        // smoothing rounds that carry the warp past the scan's edge
  // The content's landmarks onto the scan's (face_landmarks.h): the first placement, a pull in
  // every ICP round, and a warp that pins each. Off, or with fewer than five landmarks on
  // both, the nose tip alone places the face, as before.
  bool pin_landmarks = true;
  double min_landmark_confidence = 0.15;  // scan landmarks less clear than this are not used
  // The landmarks that one similarity takes to within this of the scan's are used; the rest
  // are left out as found in the wrong place. Fewer than min_landmarks: the nose tip alone.
  double landmark_inlier_mm = 35;
  size_t min_landmarks = 6;
};

struct FitReport {
  double scale = 1;                // content mm -> scan mm
  Rigid3d scan_from_content;       // after the scale
  double icp_rms_mm = 0;           // over the pairs kept in the last round
  size_t icp_pairs = 0;
  size_t skin_vertices = 0, skin_on_scan = 0;  // skin vertices whose ray met the scan
  Eigen::Vector3d nose_tip_scan = Eigen::Vector3d::Zero();
  size_t landmarks_pinned = 0;  // content landmarks warped onto the scan's (0: the nose tip alone placed it)
  double landmark_rms_mm = 0;   // between them after the ICP, before the warp
  // Found on the scan and in the content, but not used: not where the placing similarity puts
  // the content's, or all of them when too few agree to place the face.
  std::vector<std::string> landmarks_left_out;
};

struct FittedHead {
  HeadContent content;  // positions and morph deltas in the scan's frame (GFX3)
  FitReport report;
};

// `surface` in GFX3 (the calibration's surface.ply). Pure: no I/O.
Result<FittedHead> fit_to_surface(const HeadContent& content, const TriangleMesh& surface, const FaceFrame& frame,
                                  const FitOptions& options = {});

}  // namespace touchshell::render
