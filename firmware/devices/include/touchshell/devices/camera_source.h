#pragma once
// A camera: 8-bit monochrome frames with the time of their capture.

#include <opencv2/core.hpp>

#include <span>
#include <string>

#include "touchshell/core/board.h"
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

  // Fixed exposure and gain with every auto mode off: now if the camera is open, and again
  // each time it opens (a camera that comes back after an unplug has its defaults again).
  // Returns what the device really set, read back where the device can. An error names the
  // camera and the control it lacks; the camera is then left as it was. From the capture
  // thread, or from any thread while no capture runs.
  virtual Result<CameraControls> set_controls(const CameraControls& controls);
};

// Starts every camera; the first failure is returned (the cameras before it stay started).
Status start_cameras(std::span<CameraSource* const> cameras);

// Sets each camera's profile for `mode` from the board's cameras (the same order; a camera
// without one is left as it is) and logs what each device set. The first error is returned.
Status apply_camera_profiles(std::span<CameraSource* const> cameras, const std::vector<CameraConfig>& configs, CameraMode mode);

}  // namespace touchshell
