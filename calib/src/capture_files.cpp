#include "touchshell/calib/capture_files.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "captures.h"
#include "touchshell/core/atomic_file.h"

namespace touchshell::calib {
namespace {

using nlohmann::json;

constexpr int kFormat = 1;

Result<cv::Mat> read_grey(const std::filesystem::path& file, ImageSize expected) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return make_error(fmt::format("{}: missing (the capture's index names it)", file.string()));
  cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty()) return make_error(fmt::format("{}: cannot read the image", file.string()));
  if (expected.width > 0 && (image.cols != expected.width || image.rows != expected.height)) {
    return make_error(fmt::format("{}: is {}x{}, but the camera's images are {}x{}", file.string(), image.cols, image.rows,
                                  expected.width, expected.height));
  }
  return image;
}

}  // namespace

Status write_scan_capture(const std::filesystem::path& dir, const SavedScanCapture& saved, const std::vector<Pattern>& patterns) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return make_error(fmt::format("{}: cannot create the capture folder: {}", dir.string(), ec.message()));
  const ScanCapture& capture = saved.capture;
  if (capture.images.empty()) return make_error("capture: no images to write");
  json cameras = json::array();
  for (size_t c = 0; c < saved.cameras.size(); ++c) {
    std::filesystem::create_directories(dir / saved.cameras[c], ec);
    if (ec) return make_error(fmt::format("{}: cannot create the folder: {}", (dir / saved.cameras[c]).string(), ec.message()));
    const cv::Mat& any = capture.images.begin()->second.at(c);
    cameras.push_back({{"name", saved.cameras[c]}, {"width", any.cols}, {"height", any.rows}});
  }
  json entries = json::array();
  for (const Pattern& p : patterns) {
    const auto images = capture.images.find(p.name);
    if (images == capture.images.end() || images->second.size() != saved.cameras.size()) {
      return make_error(fmt::format("capture: pattern {} has no image for every camera", p.name));
    }
    json files = json::array();
    for (size_t c = 0; c < saved.cameras.size(); ++c) {
      const std::string relative = saved.cameras[c] + "/" + p.name + ".png";
      if (!cv::imwrite((dir / relative).string(), images->second[c])) {
        return make_error(fmt::format("{}: cannot write the image", (dir / relative).string()));
      }
      files.push_back(relative);
    }
    json entry = {{"name", p.name}, {"files", files}};
    if (const auto t = capture.timestamps.find(p.name); t != capture.timestamps.end()) entry["timestamps_ns"] = t->second;
    entries.push_back(std::move(entry));
  }
  const json index = {{"format", kFormat},
                      {"kind", "touchshell scan capture"},
                      {"strategy", saved.strategy},
                      {"projector", {{"name", saved.projector_name}, {"width", saved.projector.width}, {"height", saved.projector.height}}},
                      {"display_latency_frames", capture.latency_frames},
                      {"frames_per_pattern", capture.frames_per_pattern},
                      {"cameras", cameras},
                      {"patterns", entries}};
  return write_file_atomically(dir / "index.json", index.dump(2) + "\n");
}

Result<SavedScanCapture> read_scan_capture(const std::filesystem::path& dir) {
  const std::filesystem::path file = dir / "index.json";
  std::ifstream in(file);
  if (!in) return make_error(fmt::format("{}: no capture index (a folder written by 'touchshell calibrate --save-capture')", file.string()));
  const json index = json::parse(in, nullptr, false);
  if (index.is_discarded()) return make_error(fmt::format("{}: not valid JSON", file.string()));
  SavedScanCapture out;
  try {
    if (index.at("format").get<int>() != kFormat) {
      return make_error(fmt::format("{}: format {} is not the one this build reads ({})", file.string(), index.at("format").get<int>(), kFormat));
    }
    out.strategy = index.at("strategy").get<std::string>();
    if (out.strategy != "circles" && out.strategy != "gray") {
      return make_error(fmt::format("{}: strategy \"{}\" is neither circles nor gray", file.string(), out.strategy));
    }
    const auto& p = index.at("projector");
    out.projector_name = p.at("name").get<std::string>();
    out.projector = {p.at("width").get<int>(), p.at("height").get<int>()};
    if (out.projector.width <= 0 || out.projector.height <= 0) return make_error(fmt::format("{}: projector: the size must be positive", file.string()));
    out.capture.latency_frames = index.at("display_latency_frames").get<int>();
    out.capture.frames_per_pattern = index.at("frames_per_pattern").get<int>();
    std::vector<ImageSize> sizes;
    for (const auto& c : index.at("cameras")) {
      out.cameras.push_back(c.at("name").get<std::string>());
      sizes.push_back({c.at("width").get<int>(), c.at("height").get<int>()});
    }
    if (out.cameras.empty()) return make_error(fmt::format("{}: cameras: none", file.string()));
    for (const auto& entry : index.at("patterns")) {
      const std::string name = entry.at("name").get<std::string>();
      const auto& files = entry.at("files");
      if (files.size() != out.cameras.size()) {
        return make_error(fmt::format("{}: pattern {}: {} files for {} cameras", file.string(), name, files.size(), out.cameras.size()));
      }
      std::vector<cv::Mat> images;
      for (size_t c = 0; c < files.size(); ++c) {
        auto image = read_grey(dir / files[c].get<std::string>(), sizes[c]);
        if (!image) return image.error();
        images.push_back(std::move(*image));
      }
      out.capture.images[name] = std::move(images);
      if (entry.contains("timestamps_ns")) out.capture.timestamps[name] = entry.at("timestamps_ns").get<std::vector<Nanoseconds>>();
    }
  } catch (const json::exception& e) {
    return make_error(fmt::format("{}: not a capture index: {}", file.string(), e.what()));
  }
  return out;
}

std::vector<std::string> opencv_gray_code_order(ImageSize projector) {
  std::vector<std::string> names;
  for (const Pattern& p : gray_code_patterns(projector)) {
    if (p.kind == PatternKind::gray_code || p.kind == PatternKind::inverse_gray_code) names.push_back(p.name);
  }
  names.push_back("white");
  names.push_back("black");
  return names;
}

Result<SavedScanCapture> read_opencv_gray_code_capture(const std::filesystem::path& dir, ImageSize projector) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return make_error(fmt::format("{}: no such folder of captured images", dir.string()));
  if (projector.width <= 0 || projector.height <= 0) return make_error("OpenCV capture: the projector size is needed (--projector-size WxH)");
  std::vector<std::filesystem::path> folders;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.is_directory()) folders.push_back(e.path());
  }
  std::sort(folders.begin(), folders.end());
  if (folders.empty()) return make_error(fmt::format("{}: no camera folders (OpenCV's layout: DIR/<camera>/<images>)", dir.string()));
  const std::vector<std::string> order = opencv_gray_code_order(projector);
  SavedScanCapture out;
  out.strategy = "gray";
  out.projector = projector;
  out.capture.frames_per_pattern = 1;
  for (const auto& folder : folders) {
    const std::vector<std::filesystem::path> files = images_in(folder);
    if (files.size() != order.size()) {
      return make_error(fmt::format("{}: {} images, but a {}x{} projector's Gray code has {} ({} patterns and their inverses, "
                                    "then white and black)",
                                    folder.string(), files.size(), projector.width, projector.height, order.size(),
                                    (order.size() - 2) / 2));
    }
    out.cameras.push_back(folder.filename().string());
    ImageSize size;
    for (size_t k = 0; k < files.size(); ++k) {
      auto image = read_grey(files[k], size);
      if (!image) return image.error();
      size = {image->cols, image->rows};
      out.capture.images[order[k]].push_back(std::move(*image));
    }
  }
  return out;
}

}  // namespace touchshell::calib
