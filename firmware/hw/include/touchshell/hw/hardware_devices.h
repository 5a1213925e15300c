#pragma once
// The real devices of a board (every camera, projector and GPIO line that is not `sim`),
// opened as one DeviceSet: V4L2 or replay cameras, an offscreen projector, libgpiod lines.
// Each failure names the device and what is wrong; nothing stays open after one.

#include <memory>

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

// Opens the board's devices; the board must have no `sim` devices. The projector given to
// the DeviceSet is the first one. The KMS projector is not a DeviceSet projector in this
// build (the daemon's KMS scan-out is not written): a board with one is an error that says so.
Result<std::unique_ptr<DeviceSet>> open_hardware_devices(const Board& board);

}  // namespace touchshell::hw
