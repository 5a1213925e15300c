#pragma once
// Building the lookup table (touchshell/core/lookup_table.h) from a calibration: every camera
// pixel and every projector pixel cast into the dense surface with Embree, with visibility
// checks toward the projector and each camera. Pure (no I/O).

#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/lookup_table.h"
#include "touchshell/core/mesh.h"
#include "touchshell/core/rigid_transform.h"

namespace touchshell::calib {

struct LutView {
  std::string name;
  CameraModel model;
  Rigid3d from_gfx3;  // camera_from_gfx3 or projector_from_gfx3
};

struct LutInput {
  std::vector<LutView> cameras;
  LutView projector;
  const TriangleMesh* surface = nullptr;  // the dense surface in GFX3, with normals
  std::string board_id;        // the board's name: a table only loads for its own board
  std::string calibration_id;  // names the calibration it came from
};

struct LutBuildOptions {
  unsigned threads = 0;  // 0: one per hardware thread
  // A point counts as visible from a camera or the projector when the ray toward it meets
  // the surface no nearer than this before it.
  float visibility_tolerance_mm = 0.3f;
  Status check() const;
};

// Camera pixels: the ray meets the surface and the projector reaches that point. Projector
// pixels: the ray meets the surface; each camera that sees the point gets its CAM2.
Result<LookupTable> build_lookup_table(const LutInput& input, const LutBuildOptions& options);

}  // namespace touchshell::calib
