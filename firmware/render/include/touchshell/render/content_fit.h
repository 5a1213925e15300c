#pragma once
// Fitting head content to the calibrated shell, so that the face sits on the scanned surface
// instead of floating in front of or behind it (docs/rendering.md, "Fitting content").
//
// 1. Orientation: the content faces where the projector looks (a rear projector sits
//    behind the face, looking out through it) and its up is the projector image's up.
// 2. Landmark: the content's nose tip goes onto the scan's most forward point.
// 3. ICP: a similarity transform (rotation, translation, one scale) refined by iterated
//    closest points between the scan and the content's skin (Umeyama's fit each round).
// 4. Warp: every vertex of every part moves along the ray from the head's centre by the
//    distance between the content's skin and the scan on that ray, so the skin lands on the
//    scan exactly and the eyes, mouth and tongue keep their place against it. Where the scan
//    has no surface (outside what was calibrated) the warp is carried on smoothly from the
//    neighbours. Morph targets are warped the same way, so a blendshape slides over the
//    shell too.

#include "touchshell/core/mesh.h"
#include "touchshell/core/rigid_transform.h"
#include "touchshell/render/head_content.h"

namespace touchshell::render {

struct FaceFrame {
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();  // the face looks this way, in the scan's frame
  Eigen::Vector3d up = -Eigen::Vector3d::UnitY();
};

// The projector's optical axis and its image's up, in GFX3.
FaceFrame face_frame_from_projector(const Rigid3d& projector_from_gfx3);

struct FitOptions {
  int icp_rounds = 15;
  size_t icp_samples = 4000;    // scan vertices paired per round
  double max_pair_mm = 25;      // pairs further apart are left out (parts of the scan the content lacks)
  double min_scale = 0.5, max_scale = 2.0;
  int fill_rounds = 200;        // smoothing rounds that carry the warp past the scan's edge
};

struct FitReport {
  double scale = 1;                // content mm -> scan mm
  Rigid3d scan_from_content;       // after the scale
  double icp_rms_mm = 0;           // over the pairs kept in the last round
  size_t icp_pairs = 0;
  size_t skin_vertices = 0, skin_on_scan = 0;  // skin vertices whose ray met the scan
  Eigen::Vector3d nose_tip_scan = Eigen::Vector3d::Zero();
};

struct FittedHead {
  HeadContent content;  // positions and morph deltas in the scan's frame (GFX3)
  FitReport report;
};

// `surface` in GFX3 (the calibration's surface.ply). Pure: no I/O.
Result<FittedHead> fit_to_surface(const HeadContent& content, const TriangleMesh& surface, const FaceFrame& frame,
                                  const FitOptions& options = {});

}  // namespace touchshell::render
