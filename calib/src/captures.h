#pragma once
// Internal to calib: reading one pattern's capture out of a camera's captures.

#include <fmt/format.h>

#include <map>
#include <opencv2/core.hpp>
#include <string>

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

}  // namespace touchshell::calib
