#pragma once
// A projector: shows whole images. The light reaches the shell some frames later (display
// latency); callers that need to know when must measure it from camera frames.

#include <opencv2/core.hpp>

#include <string>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"

namespace touchshell {

class ProjectorOutput {
 public:
  virtual ~ProjectorOutput() = default;
  virtual const std::string& name() const = 0;
  virtual ImageSize size() const = 0;
  virtual double refresh_hz() const = 0;
  // Queues the image for the next refresh. CV_8UC1 (grey) or CV_8UC3 (BGR), of size().
  virtual Status show(const cv::Mat& image) = 0;
};

}  // namespace touchshell
