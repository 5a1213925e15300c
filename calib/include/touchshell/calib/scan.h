#pragma once
// The structured-light scan from decoded circles to the dense surface (pure), and the files
// it writes.

#include <filesystem>
#include <map>
#include <vector>

#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/circle_decoding.h"
#include "touchshell/calib/surface.h"
#include "touchshell/calib/triangulation.h"

namespace touchshell::calib {

struct ScanResult {
  int circles_projected = 0;
  std::vector<int> circles_detected;  // per camera: reliably decoded there
  int circles_triangulated = 0;       // seen by two or more cameras that agree
  int circles_reliable = 0;           // and kept in the surface
  double triangulation_rms_px = 0;    // over the reliable circles
  std::map<int, Eigen::Vector3d> points;  // reliable circle ID -> GFX3
  DenseSurface surface;
};

Result<ScanResult> reconstruct_surface(const CircleGrid& grid, const std::vector<CameraDecoding>& decodings,
                                       const std::vector<CameraFileEntry>& cameras,
                                       const TriangulationOptions& triangulation, const SurfaceOptions& surface);

// The capture of the full pattern with each decoded circle marked (green: in the surface,
// yellow: decoded but not kept), for people to look at.
cv::Mat decoded_circles_picture(const cv::Mat& capture, const CameraDecoding& decoding, const std::set<int>& reliable);

// A shaded picture of the surface as camera `camera` sees it.
cv::Mat surface_picture(const TriangleMesh& surface_gfx3, const CameraFileEntry& camera);

}  // namespace touchshell::calib
