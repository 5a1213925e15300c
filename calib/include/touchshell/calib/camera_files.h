#pragma once
// The files camera calibration writes: cameras.json (all cameras, read back by later
// calibration steps and by other engines), one OpenCV YAML file per camera, and the
// camera part of report.json. The format is in docs/calibration.md.

#include <nlohmann/json_fwd.hpp>

#include <filesystem>
#include <vector>

#include "touchshell/calib/camera_calibration.h"

namespace touchshell::calib {

struct CameraFileEntry {
  std::string name;
  CameraModel model;
  Rigid3d camera_from_gfx3;
};

// cameras.json and camera_<name>.yml into `dir` (created if needed), each written whole.
Status write_camera_files(const CameraRigCalibration& calibration, const std::filesystem::path& dir);
Result<std::vector<CameraFileEntry>> read_cameras_json(const std::filesystem::path& file);

// The report's camera keys: ok, failures, cameras [{name, rms_px, ...}], pairs.
nlohmann::json camera_report(const CameraRigCalibration& calibration);

nlohmann::json to_json(const CameraModel& model);
nlohmann::json to_json(const Rigid3d& transform);
// The inverses of to_json; they throw nlohmann::json::exception on a missing or mistyped
// field, and give an error for values a model cannot have.
Result<CameraModel> model_from_json(const nlohmann::json& model);
Rigid3d rigid_from_json(const nlohmann::json& transform);

// One device in OpenCV's FileStorage YAML: `name_key` (camera_name, projector_name), the
// image size, camera_matrix, distortion_coefficients, the pose from GFX3 and the RMS.
std::string opencv_yaml(const std::string& name_key, const std::string& name, const CameraModel& model,
                        const Rigid3d& from_gfx3, double rms_px);

}  // namespace touchshell::calib
