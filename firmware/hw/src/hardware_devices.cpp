#include "touchshell/hw/hardware_devices.h"

#include <fmt/format.h>

#include "touchshell/hw/gpiod_line.h"
#include "touchshell/hw/libcamera_camera.h"
#include "touchshell/hw/pwm_trigger.h"
#include "touchshell/hw/replay_camera.h"
#include "touchshell/hw/v4l2_camera.h"

namespace touchshell::hw {
namespace {

class HardwareDevices final : public DeviceSet {
 public:
  std::vector<CameraSource*> camera_sources() override {
    std::vector<CameraSource*> out;
    for (auto& c : cameras) out.push_back(c.get());
    return out;
  }
  ProjectorOutput& projector() override { return *projector_output; }
  std::vector<GpioLine*> gpio_lines() override {
    std::vector<GpioLine*> out;
    for (auto& l : lines) out.push_back(l.get());
    return out;
  }
  Clock& clock() override { return steady; }
  CameraTrigger* camera_trigger() override { return trigger.get(); }

  SteadyClock steady;
  std::vector<std::unique_ptr<CameraSource>> cameras;
  std::unique_ptr<ProjectorOutput> projector_output;
  std::vector<std::unique_ptr<GpioLine>> lines;
  std::unique_ptr<CameraTrigger> trigger;
};

}  // namespace

Status OffscreenProjector::show(const cv::Mat& image) {
  if (image.cols != size_.width || image.rows != size_.height || (image.type() != CV_8UC1 && image.type() != CV_8UC3)) {
    return make_error(fmt::format("projector {}: expected a {}x{} grey or BGR image, got {}x{}", name_, size_.width, size_.height,
                                  image.cols, image.rows));
  }
  std::lock_guard lock(mutex_);
  image.copyTo(last_);
  return {};
}

cv::Mat OffscreenProjector::last_image() const {
  std::lock_guard lock(mutex_);
  return last_.clone();
}

Result<std::unique_ptr<ProjectorOutput>> offscreen_in_place_of_kms(const ProjectorConfig& config) {
  return std::unique_ptr<ProjectorOutput>(std::make_unique<OffscreenProjector>(config.name, config.resolution, config.refresh_hz));
}

Result<std::unique_ptr<DeviceSet>> open_hardware_devices(const Board& board, const KmsProjectorFactory& kms) {
  auto devices = std::make_unique<HardwareDevices>();
  std::shared_ptr<ReplayTimeline> replay_timeline;
  for (const auto& c : board.cameras) {
    switch (c.backend) {
      case CameraBackend::v4l2: {
        auto device = make_system_v4l2_device();
        if (!device) {
          return make_error(fmt::format("camera {}: this build has no V4L2 backend; install libv4l-dev (toolchain/setup-host.sh) and rebuild", c.name));
        }
        V4l2CameraOptions options;
        options.name = c.name;
        options.device = c.device;
        options.size = c.resolution;
        options.fps = c.fps;
        devices->cameras.push_back(std::make_unique<V4l2Camera>(std::move(options), std::move(device), devices->steady));
        break;
      }
      case CameraBackend::replay:
        // The cameras of one recording keep the times between them.
        if (!replay_timeline) replay_timeline = std::make_shared<ReplayTimeline>();
        devices->cameras.push_back(
            std::make_unique<ReplayCamera>(ReplayCameraOptions{c.name, c.device, c.resolution, c.fps, true, replay_timeline}, devices->steady));
        break;
      case CameraBackend::libcamera: {
        auto system = system_libcamera();
        if (!system) return make_error(fmt::format("camera {}: {}", c.name, system.error().message));
        LibcameraCameraOptions options;
        options.name = c.name;
        options.device = c.device;
        options.size = c.resolution;
        options.fps = c.fps;
        devices->cameras.push_back(std::make_unique<LibcameraCamera>(std::move(options), std::move(*system), devices->steady));
        break;
      }
      case CameraBackend::sim:
        return make_error(fmt::format("camera {}: a sim camera on a board with real devices; a board is all sim or none", c.name));
    }
  }
  const ProjectorConfig& p = board.projectors.front();
  switch (p.backend) {
    case ProjectorBackend::offscreen:
      devices->projector_output = std::make_unique<OffscreenProjector>(p.name, p.resolution, p.refresh_hz);
      break;
    case ProjectorBackend::kms: {
      if (!kms) return make_error(fmt::format("projector {}: this program has no KMS output", p.name));
      auto opened = kms(p);
      if (!opened) return opened.error();
      devices->projector_output = std::move(*opened);
      break;
    }
    case ProjectorBackend::sim:
      return make_error(fmt::format("projector {}: a sim projector on a board with real devices; a board is all sim or none", p.name));
  }
  for (const auto& g : board.gpio) {
    auto line = open_gpiod_line(g, "touchshelld");
    if (!line) return line.error();
    devices->lines.push_back(std::move(*line));
  }
  if (board.camera_trigger) {
    const CameraTriggerConfig& t = *board.camera_trigger;
    if (t.backend != CameraTriggerBackend::pwm) {
      return make_error(fmt::format("camera_trigger: a {} trigger on a board with real devices; a board is all sim or none", to_string(t.backend)));
    }
    PwmTriggerOptions options;
    options.chip = pwm_chip_folder(t.chip);
    options.channel = t.channel;
    devices->trigger = std::make_unique<PwmTrigger>(std::move(options));
  }
  return std::unique_ptr<DeviceSet>(std::move(devices));
}

}  // namespace touchshell::hw
