#pragma once
// Exports of a calibration for other tools and engines (docs/exports.md): the lookup table
// as CSV rows like the paper's Table 1, the dense surface as glTF 2.0, and the cameras and
// projector as JSON for OpenCV, OpenGL, Unity and Unreal.

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <ostream>
#include <vector>

#include "touchshell/calib/lut_builder.h"
#include "touchshell/core/mesh.h"

namespace touchshell::calib {

// One row per projector pixel with a surface point: for each camera x, y (empty cells where
// it does not see the point), then the projector's u, v, then GFX3 x, y, z: 2I + 2P + 3
// columns with I cameras and P = 1 projector. `step` keeps every step-th pixel each way.
Status write_lut_csv(const LookupTable& lut, const std::vector<std::string>& camera_names, int step, std::ostream& out);

// The surface as a binary glTF (.glb): positions and normals, GFX3 millimetres, as stored.
Status write_surface_glb(const TriangleMesh& surface, const std::filesystem::path& file);

// Each device (cameras, then the projector) with its OpenCV model and pose, the OpenGL
// projection for [near, far], and its placement in Unity (left-handed, y up, metres) and
// Unreal (left-handed, z up, centimetres) with the physical-camera lens shift.
nlohmann::json engine_calibration(const std::vector<LutView>& cameras, const LutView& projector, double near_mm,
                                  double far_mm);

}  // namespace touchshell::calib
