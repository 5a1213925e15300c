#include "touchshell/calib/camera_files.h"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "touchshell/core/atomic_file.h"

namespace touchshell::calib {

using nlohmann::json;

json to_json(const CameraModel& m) {
  const auto& k = m.intrinsics();
  const auto& d = m.distortion();
  return {{"resolution", {m.size().width, m.size().height}},
          {"focal_px", {k.fx, k.fy}},
          {"principal_point_px", {k.cx, k.cy}},
          {"distortion", {d.k1, d.k2, d.p1, d.p2, d.k3}}};
}

json to_json(const Rigid3d& t) {
  json rows = json::array();
  const Eigen::Matrix3d r = t.rotation_matrix();
  for (int i = 0; i < 3; ++i) rows.push_back({r(i, 0), r(i, 1), r(i, 2)});
  return {{"rotation", rows}, {"translation_mm", {t.translation.x(), t.translation.y(), t.translation.z()}}};
}

Result<CameraModel> model_from_json(const json& m) {
  const auto f = m.at("focal_px"), p = m.at("principal_point_px"), d = m.at("distortion"), res = m.at("resolution");
  return CameraModel::create({res.at(0).get<int>(), res.at(1).get<int>()},
                             {f.at(0).get<double>(), f.at(1).get<double>(), p.at(0).get<double>(), p.at(1).get<double>()},
                             {d.at(0).get<double>(), d.at(1).get<double>(), d.at(2).get<double>(), d.at(3).get<double>(),
                              d.at(4).get<double>()});
}

Rigid3d rigid_from_json(const json& pose) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = pose.at("rotation").at(i).at(j).get<double>();
  }
  const auto& t = pose.at("translation_mm");
  return Rigid3d(r, Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()));
}

std::string opencv_yaml(const std::string& name_key, const std::string& name, const CameraModel& model,
                        const Rigid3d& from_gfx3, double rms_px) {
  cv::FileStorage yaml(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
  cv::Mat k, r, t;
  cv::eigen2cv(model.K(), k);
  cv::eigen2cv(Eigen::Matrix3d(from_gfx3.rotation_matrix()), r);
  cv::eigen2cv(Eigen::Vector3d(from_gfx3.translation), t);
  const auto& d = model.distortion();
  yaml << name_key << name << "image_width" << model.size().width << "image_height" << model.size().height
       << "camera_matrix" << k << "distortion_coefficients" << (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3)
       << "rotation_from_gfx3" << r << "translation_from_gfx3_mm" << t << "rms_px" << rms_px;
  return yaml.releaseAndGetString();
}

Status write_camera_files(const CameraRigCalibration& calibration, const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(fmt::format("{}: cannot create the folder: {}", dir.string(), ec.message()));
  json doc = {{"format", 1},
              {"frame", "GFX3: camera 0's frame, millimetres; x_in_camera = R * x_in_gfx3 + t"},
              {"cameras", json::array()}};
  for (const auto& c : calibration.cameras) {
    doc["cameras"].push_back({{"name", c.name},
                              {"model", to_json(c.model)},
                              {"camera_from_gfx3", to_json(c.camera_from_gfx3)},
                              {"rms_px", c.rms_px},
                              {"joint_rms_px", c.joint_rms_px}});
    // OpenCV's own format, for tools that read it directly.
    if (auto s = write_file_atomically(dir / fmt::format("camera_{}.yml", c.name),
                                       opencv_yaml("camera_name", c.name, c.model, c.camera_from_gfx3, c.rms_px));
        !s) {
      return s;
    }
  }
  return write_file_atomically(dir / "cameras.json", doc.dump(2) + "\n");
}

Result<std::vector<CameraFileEntry>> read_cameras_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return make_error(fmt::format("{}: cannot read", file.string()));
  std::stringstream text;
  text << in.rdbuf();
  std::vector<CameraFileEntry> out;
  try {
    const json doc = json::parse(text.str());
    if (doc.at("format").get<int>() != 1) return make_error(fmt::format("{}: format {} is not supported", file.string(), doc.at("format").dump()));
    for (const auto& c : doc.at("cameras")) {
      auto model = model_from_json(c.at("model"));
      if (!model) return make_error(fmt::format("{}: camera {}: {}", file.string(), c.at("name").dump(), model.error().message));
      out.push_back({c.at("name").get<std::string>(), *model, rigid_from_json(c.at("camera_from_gfx3"))});
    }
  } catch (const json::exception& e) {
    return make_error(fmt::format("{}: not a valid cameras.json: {}", file.string(), e.what()));
  }
  return out;
}

json camera_report(const CameraRigCalibration& calibration) {
  json cameras = json::array();
  for (const auto& c : calibration.cameras) {
    json views = json::array();
    for (const auto& v : c.views) {
      views.push_back({{"view", v.view}, {"rms_px", v.rms_px}, {"used", v.used}, {"reason", v.reason}});
    }
    cameras.push_back({{"name", c.name}, {"rms_px", c.rms_px}, {"joint_rms_px", c.joint_rms_px},
                       {"views_used", std::count_if(c.views.begin(), c.views.end(), [](const auto& v) { return v.used; })},
                       {"views", views}});
  }
  json pairs = json::array();
  for (const auto& p : calibration.pairs) {
    pairs.push_back({{"cameras", {calibration.cameras[p.camera_a].name, calibration.cameras[p.camera_b].name}},
                     {"common_views", p.common_views}, {"rms_px", p.rms_px}});
  }
  return {{"ok", calibration.ok()}, {"failures", calibration.failures}, {"cameras", cameras},
          {"pairs", pairs}, {"joint_rms_px", calibration.joint_rms_px}};
}

}  // namespace touchshell::calib
