#pragma once
// Calibration stage II on a calibration folder that holds stage I's files (cameras.json,
// circles.json, surface.ply): the projector from the scan's correspondences, then the
// lookup table, with the quality gates that decide whether the calibration may be used.
// Writes calibration.json, projector_<name>.yml, lut.bin and pictures/lut_*.png.

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "touchshell/calib/camera_capture.h"
#include "touchshell/calib/camera_files.h"
#include "touchshell/calib/lut_builder.h"
#include "touchshell/calib/projector_calibration.h"

namespace touchshell::calib {

struct Stage2Options {
  std::string board_id;            // the board's name, written into the table
  std::string projector_name = "projector";
  ImageSize projector;             // the board's projector resolution
  ProjectorCalibrationOptions projector_options;
  LutBuildOptions lut_options;
  // Quality gates.
  double max_projector_rms_px = 1.0;
  // Holes: pixels without an entry inside the covered projector area. A calibration that
  // lost a cheek (about a tenth of a face) must fail. The thin crevices of a creased shell,
  // where no smooth surface can be measured, may pass: Suzanne's brows and eye sockets make
  // 11 % in all, the largest 2.4 %. Both show in pictures/lut_projector_coverage.png.
  double max_hole_fraction = 0.15;
  double max_largest_hole_fraction = 0.05;
  double max_projector_distance_mm = 3000;
  ProgressFn progress;  // optional: projector calibration, lookup table, pictures
};

struct Stage2Result {
  ProjectorCalibration projector;
  double projector_s = 0, lut_build_s = 0;
  size_t lut_bytes = 0;
  double hole_fraction = 0, largest_hole_fraction = 0;
  std::vector<double> camera_coverage;  // per camera: the fraction of its pixels with an entry
  std::vector<std::string> failures;    // the gates that failed, with reasons
  nlohmann::json report() const;        // the report.json keys: projector, lut
};

// Reads the projector correspondences from circles.json.
Result<std::vector<ProjectorCorrespondence>> read_correspondences(const std::filesystem::path& circles_json);

// The projector's model and pose as written in calibration.json.
struct ProjectorFileEntry {
  std::string name;
  CameraModel model;
  Rigid3d projector_from_gfx3;
};
Result<ProjectorFileEntry> read_projector(const std::filesystem::path& calibration_json);

Result<Stage2Result> run_stage2(const std::filesystem::path& dir, const Stage2Options& options);

}  // namespace touchshell::calib
