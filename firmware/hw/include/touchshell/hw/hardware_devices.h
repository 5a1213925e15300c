#pragma once
// The real devices of a board (every camera, projector and GPIO line that is not `sim`),
// opened as one DeviceSet: V4L2, libcamera or replay cameras, an offscreen projector, libgpiod lines.
// Each failure names the device and what is wrong; nothing stays open after one.

#include <functional>
#include <memory>
#include <mutex>

#include "touchshell/core/board.h"
#include "touchshell/devices/device_set.h"
#include "touchshell/devices/projector_output.h"

namespace touchshell::hw {

// A projector without a display: it keeps the last image shown (the panel's preview, PNG
// dumps, tests on replayed frames).
class OffscreenProjector final : public ProjectorOutput {
 public:
  OffscreenProjector(std::string name, ImageSize size, double refresh_hz) : name_(std::move(name)), size_(size), refresh_hz_(refresh_hz) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return size_; }
  double refresh_hz() const override { return refresh_hz_; }
  Status show(const cv::Mat& image) override;
  cv::Mat last_image() const;

 private:
  std::string name_;
  ImageSize size_;
  double refresh_hz_;
  mutable std::mutex mutex_;
  cv::Mat last_;
};

// Opens a KMS projector. The scan-out lives with the renderer (firmware/render), which this
// layer may not use: the daemon passes it in.
using KmsProjectorFactory = std::function<Result<std::unique_ptr<ProjectorOutput>>(const ProjectorConfig&)>;

// For programs that project nothing (touchshell record, sense): an offscreen projector of
// the KMS projector's size in its place, so that the display stays as it is.
Result<std::unique_ptr<ProjectorOutput>> offscreen_in_place_of_kms(const ProjectorConfig& config);

// Opens the board's devices; the board must have no `sim` devices. The projector given to
// the DeviceSet is the first one; a KMS one needs `kms` (without it, the error says so).
Result<std::unique_ptr<DeviceSet>> open_hardware_devices(const Board& board, const KmsProjectorFactory& kms = {});

}  // namespace touchshell::hw
