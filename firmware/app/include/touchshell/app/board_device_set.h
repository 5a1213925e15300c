#pragma once
// The one place a board's devices are made, for the daemon and for the touchshell tool: the
// simulated rig on a sim board (its cameras through the real V4L2 backend over user-space
// devices when the board says sim.cameras_through_v4l2), the real backends (firmware/hw)
// otherwise. Everything past this takes the same path on every board.

#include <memory>

#include "touchshell/core/board.h"
#include "touchshell/devices/device_set.h"
#include "touchshell/hw/hardware_devices.h"

namespace touchshell::sim {
class Rig;
}

namespace touchshell::app {

struct OpenedDevices {
  std::unique_ptr<DeviceSet> devices;
  sim::Rig* rig = nullptr;  // the simulated rig behind them (scenarios play there); null on real devices
};

// `sim_clock`: the clock a sim rig runs on (real devices keep their own steady clock); it
// must outlive the devices. `kms` opens a KMS projector (open_kms_projector, or an
// offscreen one in its place for programs that project nothing). The board's camera_trigger,
// if it has one, pulses from here on, at the triggered cameras' rate, until the devices close.
Result<OpenedDevices> open_board_devices(const Board& board, Clock& sim_clock, const hw::KmsProjectorFactory& kms);

}  // namespace touchshell::app
