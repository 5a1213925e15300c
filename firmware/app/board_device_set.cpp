#include "touchshell/app/board_device_set.h"

#include <fmt/format.h>

#include "touchshell/hw/user_space_v4l2.h"
#include "touchshell/hw/v4l2_camera.h"
#include "touchshell/sim/rig.h"

namespace touchshell::app {
namespace {

// The rig's projector, GPIO lines, clock and jig, and its cameras seen through V4l2Camera.
class SimCamerasThroughV4l2 final : public DeviceSet {
 public:
  SimCamerasThroughV4l2(std::unique_ptr<sim::Rig> rig, const Board& board) : rig_(std::move(rig)) {
    for (size_t i = 0; i < board.cameras.size(); ++i) {
      const CameraConfig& c = board.cameras[i];
      hw::V4l2CameraOptions options;
      options.name = c.name;
      options.device = fmt::format("user-space V4L2 over sim camera {}", c.name);
      options.size = c.resolution;
      options.fps = c.fps;
      cameras_.push_back(std::make_unique<hw::V4l2Camera>(std::move(options), std::make_unique<hw::UserSpaceV4l2Device>(rig_->camera(i)),
                                                          rig_->clock()));
    }
  }
  std::vector<CameraSource*> camera_sources() override {
    std::vector<CameraSource*> out;
    for (auto& c : cameras_) out.push_back(c.get());
    return out;
  }
  ProjectorOutput& projector() override { return rig_->projector(); }
  std::vector<GpioLine*> gpio_lines() override { return rig_->gpio_lines(); }
  Clock& clock() override { return rig_->clock(); }
  CheckerboardJig* calibration_jig() override { return rig_->calibration_jig(); }
  CameraTrigger* camera_trigger() override { return rig_->camera_trigger(); }
  sim::Rig* rig() { return rig_.get(); }

 private:
  std::unique_ptr<sim::Rig> rig_;  // first: the cameras below read its cameras until they go
  std::vector<std::unique_ptr<hw::V4l2Camera>> cameras_;
};

// The board's devices, opened.
Result<OpenedDevices> open_devices(const Board& board, Clock& sim_clock, const hw::KmsProjectorFactory& kms) {
  OpenedDevices out;
  if (!board.sim) {
    auto opened = hw::open_hardware_devices(board, kms);
    if (!opened) return opened.error();
    out.devices = std::move(*opened);
    return out;
  }
  auto rig = sim::Rig::create(board, sim_clock);
  if (!rig) return rig.error();
  if (board.sim->cameras_through_v4l2) {
    auto through = std::make_unique<SimCamerasThroughV4l2>(std::move(*rig), board);
    out.rig = through->rig();
    out.devices = std::move(through);
  } else {
    out.rig = rig->get();
    out.devices = std::move(*rig);
  }
  return out;
}

// Externally triggered cameras deliver nothing without the pulse: it runs while the
// devices are open, for sensing and calibration alike.
Status start_camera_trigger(const Board& board, DeviceSet& devices) {
  CameraTrigger* trigger = devices.camera_trigger();
  if (trigger == nullptr || !board.camera_trigger) return {};
  const auto pulse = static_cast<Nanoseconds>(board.camera_trigger->pulse_us * 1e3);
  return trigger->start(board.camera_trigger_hz(), pulse);
}

}  // namespace

Result<OpenedDevices> open_board_devices(const Board& board, Clock& sim_clock, const hw::KmsProjectorFactory& kms) {
  auto opened = open_devices(board, sim_clock, kms);
  if (!opened) return opened.error();
  if (auto s = start_camera_trigger(board, *opened->devices); !s) return s.error();
  return opened;
}

}  // namespace touchshell::app
