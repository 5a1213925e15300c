#include "touchshell/calib/calibration_stage2.h"

#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "touchshell/core/atomic_file.h"
#include "touchshell/core/log.h"
#include "touchshell/core/mesh_io.h"

namespace touchshell::calib {
namespace {

using nlohmann::json;

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("calib");
  return l;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

Result<json> read_json(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return make_error(fmt::format("{}: cannot read", file.string()));
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    return make_error(fmt::format("{}: not valid JSON: {}", file.string(), e.what()));
  }
}

// The projector's coverage: green where the table has an entry, red for holes inside the
// covered area, black outside it. Also gives the hole fraction.
cv::Mat coverage_picture(const LookupTable& lut, double& hole_fraction, double& largest_hole_fraction) {
  const ImageSize size = lut.projector_size();
  cv::Mat mask(size.height, size.width, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      if (lut.projector(x, y)) mask.at<uint8_t>(y, x) = 255;
    }
  }
  // The covered area: the outer contours of the covered pixels, filled. What lies inside
  // and has no entry is a hole.
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  cv::Mat filled(mask.size(), CV_8UC1, cv::Scalar(0));
  double largest = 0;
  for (const auto& c : contours) largest = std::max(largest, cv::contourArea(c));
  std::vector<std::vector<cv::Point>> kept;
  for (const auto& c : contours) {
    if (cv::contourArea(c) >= 0.01 * largest) kept.push_back(c);  // specks are not an area
  }
  cv::drawContours(filled, kept, -1, cv::Scalar(255), cv::FILLED);
  const cv::Mat holes = filled & ~mask;
  const double area = cv::countNonZero(filled);
  hole_fraction = area > 0 ? cv::countNonZero(holes) / area : 1.0;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(holes, labels, stats, centroids, 8, CV_32S);
  int largest_hole = 0;
  for (int i = 1; i < n; ++i) largest_hole = std::max(largest_hole, stats.at<int>(i, cv::CC_STAT_AREA));
  largest_hole_fraction = area > 0 ? largest_hole / area : 1.0;
  cv::Mat picture(mask.size(), CV_8UC3, cv::Scalar(0, 0, 0));
  picture.setTo(cv::Scalar(60, 180, 60), mask);
  picture.setTo(cv::Scalar(40, 40, 230), holes);
  cv::Mat small;
  cv::resize(picture, small, cv::Size(size.width / 2, size.height / 2), 0, 0, cv::INTER_AREA);
  return small;
}

// The projector calibration's error map: each decoded circle at its projector pixel,
// coloured by how far the calibrated projector puts its surface point from it (green
// under 0.25 px, through yellow at 0.5 px, to red at 1 px and over), at half size.
cv::Mat reprojection_error_picture(const std::vector<ProjectorCorrespondence>& points, const ProjectorCalibration& projector, ImageSize size) {
  cv::Mat picture(size.height / 2, size.width / 2, CV_8UC3, cv::Scalar(30, 30, 30));
  for (const auto& p : points) {
    const auto at = projector.model.project(projector.projector_from_gfx3 * p.gfx3);
    if (!at) continue;
    const double error = (*at - p.pro2).norm();
    const double t = std::clamp((error - 0.25) / 0.75, 0.0, 1.0);  // 0 green, 0.33 yellow, 1 red
    const cv::Scalar colour = t < 1.0 / 3 ? cv::Scalar(60, 200, 60 + 3 * t * 170) : cv::Scalar(40, 220 * (1 - (t - 1.0 / 3) * 1.5), 230);
    cv::circle(picture, cv::Point(static_cast<int>(p.pro2.x() / 2), static_cast<int>(p.pro2.y() / 2)), 3, colour, cv::FILLED, cv::LINE_AA);
  }
  cv::putText(picture, fmt::format("projector reprojection error: RMS {:.2f} px; green < 0.25 px, yellow 0.5 px, red >= 1 px", projector.rms_px),
              cv::Point(12, 28), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(230, 230, 230), 1, cv::LINE_AA);
  return picture;
}

// A camera's view of the table: each covered pixel shaded by its viewing confidence.
cv::Mat camera_confidence_picture(const LookupTable& lut, int camera) {
  const ImageSize size = lut.camera_size(camera);
  cv::Mat picture(size.height, size.width, CV_8UC1, cv::Scalar(0));
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      if (auto s = lut.camera(camera, x, y)) picture.at<uint8_t>(y, x) = static_cast<uint8_t>(40 + 215 * s->confidence);
    }
  }
  cv::Mat coloured;
  cv::applyColorMap(picture, coloured, cv::COLORMAP_VIRIDIS);
  coloured.setTo(cv::Scalar(0, 0, 0), picture == 0);
  return coloured;
}

}  // namespace

json Stage2Result::report() const {
  const auto& k = projector.model.intrinsics();
  const Eigen::Vector3d centre = projector.projector_from_gfx3.inverse().translation;
  return {{"projector",
           {{"rms_px", projector.rms_px},
            {"dlt_rms_px", projector.dlt_rms_px},
            {"points", projector.points},
            {"points_used", projector.points_used},
            {"focal_px", {k.fx, k.fy}},
            {"principal_point_px", {k.cx, k.cy}},
            {"position_mm", {centre.x(), centre.y(), centre.z()}}}},
          {"lut",
           {{"file", "lut.bin"},
            {"bytes", lut_bytes},
            {"build_s", lut_build_s},
            {"hole_fraction", hole_fraction},
            {"largest_hole_fraction", largest_hole_fraction},
            {"camera_coverage", camera_coverage}}}};
}

Result<std::vector<ProjectorCorrespondence>> read_correspondences(const std::filesystem::path& circles_json) {
  auto doc = read_json(circles_json);
  if (!doc) return doc.error();
  std::vector<ProjectorCorrespondence> out;
  try {
    for (const auto& c : doc->at("circles")) {
      const auto& u = c.at("pro2");
      const auto& p = c.at("gfx3_mm");
      out.push_back({{u.at(0).get<double>(), u.at(1).get<double>()},
                     {p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>()}});
    }
  } catch (const json::exception& e) {
    return make_error(fmt::format("{}: not a valid circles.json: {}", circles_json.string(), e.what()));
  }
  return out;
}

Result<ProjectorFileEntry> read_projector(const std::filesystem::path& calibration_json) {
  auto doc = read_json(calibration_json);
  if (!doc) return doc.error();
  try {
    const auto& p = doc->at("projector");
    auto model = model_from_json(p.at("model"));
    if (!model) return make_error(fmt::format("{}: projector: {}", calibration_json.string(), model.error().message));
    return ProjectorFileEntry{p.at("name").get<std::string>(), *model, rigid_from_json(p.at("projector_from_gfx3"))};
  } catch (const json::exception& e) {
    return make_error(fmt::format("{}: not a valid calibration.json: {}", calibration_json.string(), e.what()));
  }
}

Result<Stage2Result> run_stage2(const std::filesystem::path& dir, const Stage2Options& options) {
  auto cameras = read_cameras_json(dir / "cameras.json");
  if (!cameras) return cameras.error();
  auto points = read_correspondences(dir / "circles.json");
  if (!points) return make_error(points.error().message + " (run the scan first)");
  auto surface = read_mesh(dir / "surface.ply");
  if (!surface) return make_error(surface.error().message + " (run the scan first)");
  if (surface->normals.size() != surface->positions.size()) surface->normals = vertex_normals(surface->positions, surface->triangles);

  Stage2Result out;
  auto report_progress = [&](const char* step, double percent) {
    if (options.progress) options.progress({step, percent});
  };
  report_progress("projector calibration", 0);
  auto start = std::chrono::steady_clock::now();
  auto projector = calibrate_projector(*points, options.projector, options.projector_options);
  if (!projector) return projector.error();
  out.projector = *projector;
  out.projector_s = seconds_since(start);
  logger().info("projector: RMS {:.3f} px over {} of {} points", projector->rms_px, projector->points_used, projector->points);

  // Gates on the projector: its error and whether its pose makes sense.
  if (projector->rms_px > options.max_projector_rms_px) {
    out.failures.push_back(fmt::format("projector: reprojection RMS {:.2f} px is over {:.2f} px", projector->rms_px,
                                       options.max_projector_rms_px));
  }
  const Eigen::Vector3d centre = projector->projector_from_gfx3.inverse().translation;
  if (centre.norm() > options.max_projector_distance_mm) {
    out.failures.push_back(fmt::format("projector: {:.0f} mm from camera 0, more than {:.0f} mm: not a plausible pose",
                                       centre.norm(), options.max_projector_distance_mm));
  }
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : *points) mean += p.gfx3;
  mean /= static_cast<double>(points->size());
  const Eigen::Vector3d axis = projector->projector_from_gfx3.rotation.conjugate() * Eigen::Vector3d::UnitZ();
  const double off_axis_deg = std::acos(std::clamp(axis.dot((mean - centre).normalized()), -1.0, 1.0)) * 180 / M_PI;
  if (off_axis_deg > 45) {
    out.failures.push_back(fmt::format("projector: the surface lies {:.0f} degrees off its axis: not a plausible pose", off_axis_deg));
  }

  // calibration.json: everything a run needs, in one file.
  json cameras_json = json::array();
  for (const auto& c : *cameras) {
    cameras_json.push_back({{"name", c.name}, {"model", to_json(c.model)}, {"camera_from_gfx3", to_json(c.camera_from_gfx3)}});
  }
  const std::string calibration_id = fmt::format("{}-{}", options.board_id,
                                                 std::chrono::duration_cast<std::chrono::seconds>(
                                                     std::chrono::system_clock::now().time_since_epoch())
                                                     .count());
  json calibration = {{"format", 1},
                      {"id", calibration_id},
                      {"board", options.board_id},
                      {"frame", "GFX3: camera 0's frame, millimetres; x_in_device = R * x_in_gfx3 + t"},
                      {"cameras", cameras_json},
                      {"projector",
                       {{"name", options.projector_name},
                        {"model", to_json(projector->model)},
                        {"projector_from_gfx3", to_json(projector->projector_from_gfx3)},
                        {"rms_px", projector->rms_px}}},
                      {"surface", "surface.ply"},
                      {"lut", "lut.bin"}};

  // The table.
  LutInput input;
  for (const auto& c : *cameras) input.cameras.push_back({c.name, c.model, c.camera_from_gfx3});
  input.projector = {options.projector_name, projector->model, projector->projector_from_gfx3};
  input.surface = &*surface;
  input.board_id = options.board_id;
  input.calibration_id = calibration_id;
  report_progress("lookup table", 20);
  start = std::chrono::steady_clock::now();
  auto lut = build_lookup_table(input, options.lut_options);
  if (!lut) return lut.error();
  out.lut_build_s = seconds_since(start);
  out.lut_bytes = lut->bytes().size();
  for (int c = 0; c < lut->camera_count(); ++c) {
    const ImageSize s = lut->camera_size(c);
    out.camera_coverage.push_back(static_cast<double>(lut->camera_entries(c)) / (static_cast<double>(s.width) * s.height));
  }
  report_progress("coverage pictures", 80);
  std::filesystem::create_directories(dir / "pictures");
  const cv::Mat coverage = coverage_picture(*lut, out.hole_fraction, out.largest_hole_fraction);
  cv::imwrite((dir / "pictures" / "lut_projector_coverage.png").string(), coverage);
  cv::imwrite((dir / "pictures" / "projector_error.png").string(), reprojection_error_picture(*points, *projector, lut->projector_size()));
  for (int c = 0; c < lut->camera_count(); ++c) {
    cv::imwrite((dir / "pictures" / fmt::format("lut_confidence_{}.png", (*cameras)[static_cast<size_t>(c)].name)).string(),
                camera_confidence_picture(*lut, c));
  }
  if (out.hole_fraction > options.max_hole_fraction) {
    out.failures.push_back(fmt::format("lut: {:.1f} % of the covered projector area has no surface (holes); at most {:.1f} %",
                                       100 * out.hole_fraction, 100 * options.max_hole_fraction));
  }
  if (out.largest_hole_fraction > options.max_largest_hole_fraction) {
    out.failures.push_back(fmt::format("lut: a hole of {:.1f} % of the covered projector area; at most {:.1f} % "
                                       "(see pictures/lut_projector_coverage.png)",
                                       100 * out.largest_hole_fraction, 100 * options.max_largest_hole_fraction));
  }
  if (lut->projector_entries() == 0) out.failures.push_back("lut: the projector reaches no point of the surface");

  if (auto s = lut->write(dir / "lut.bin"); !s) return s.error();
  // OpenCV's format for the projector, like the cameras'.
  if (auto s = write_file_atomically(dir / fmt::format("projector_{}.yml", options.projector_name),
                                     opencv_yaml("projector_name", options.projector_name, projector->model,
                                                 projector->projector_from_gfx3, projector->rms_px));
      !s) {
    return s.error();
  }
  if (auto s = write_file_atomically(dir / "calibration.json", calibration.dump(2) + "\n"); !s) return s.error();
  report_progress("projector and lookup table done", 100);
  return out;
}

}  // namespace touchshell::calib
