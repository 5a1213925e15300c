#pragma once
// A camera: 8-bit monochrome frames with the time of their capture.

#include <opencv2/core.hpp>

#include <span>
#include <string>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"
#include "touchshell/devices/clock.h"

namespace touchshell {

struct Frame {
  uint64_t sequence = 0;      // counts from 0 after start(); gaps mean dropped frames
  Nanoseconds timestamp = 0;  // capture time on the source's clock (mid-exposure)
  cv::Mat image;              // CV_8UC1, the camera's resolution
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  virtual const std::string& name() const = 0;
  virtual ImageSize size() const = 0;
  virtual double fps() const = 0;

  virtual Status start() = 0;
  virtual void stop() = 0;
  // Blocks until the next frame is captured and returns it. Errors name the camera.
  // Called from the camera's capture thread only.
  virtual Result<Frame> next_frame() = 0;
};

// Starts every camera; the first failure is returned (the cameras before it stay started).
Status start_cameras(std::span<CameraSource* const> cameras);

}  // namespace touchshell
