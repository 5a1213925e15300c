#pragma once
// Internal to calib: reading one pattern's capture out of a camera's captures, and the
// image files of a folder (photographs of a checkerboard, captures from other tools).

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "touchshell/core/result.h"

namespace touchshell::calib {

// The capture of pattern `name` as CV_32F; `who` names the decoder in the error.
inline Result<cv::Mat> capture_as_float(const std::map<std::string, cv::Mat>& images, const std::string& name,
                                        const char* who) {
  auto it = images.find(name);
  if (it == images.end() || it->second.empty()) return make_error(fmt::format("{}: no capture of pattern {}", who, name));
  cv::Mat f;
  it->second.convertTo(f, CV_32F);
  return f;
}

// An image file by its name: PNG, JPEG, BMP, TIFF or PGM.
inline bool is_image(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" || ext == ".pgm";
}

// The image files directly in `dir`, sorted by name.
inline std::vector<std::filesystem::path> images_in(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.is_regular_file() && is_image(e.path())) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace touchshell::calib
