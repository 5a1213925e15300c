#pragma once
// The devices of any board for the commands that capture (sense, record): the simulated rig on
// a sim board, the real or replayed cameras otherwise (firmware/hw, with an offscreen
// projector in place of a KMS one: these commands project nothing). IR mode is on.

#include <memory>

#include "touchshell/core/board.h"
#include "touchshell/devices/device_set.h"
#include "touchshell/sim/rig.h"

namespace touchshell::cli {

struct CaptureDevices {
  std::unique_ptr<DeviceSet> devices;
  sim::Rig* rig = nullptr;  // the same object on a sim board (scenarios play there); null otherwise
};

// `clock` is the rig's clock on a sim board (real devices have their own steady clock).
Result<CaptureDevices> open_capture_devices(const Board& board, Clock& clock);

}  // namespace touchshell::cli
