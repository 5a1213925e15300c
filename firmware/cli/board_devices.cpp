#include "board_devices.h"

#include "touchshell/devices/ir_mode.h"
#include "touchshell/hw/hardware_devices.h"

namespace touchshell::cli {

Result<CaptureDevices> open_capture_devices(const Board& board, Clock& clock) {
  CaptureDevices out;
  if (board.sim) {
    auto rig = sim::Rig::create(board, clock);
    if (!rig) return rig.error();
    out.rig = rig->get();
    out.devices = std::move(*rig);
  } else {
    auto opened = hw::open_hardware_devices(board, hw::offscreen_in_place_of_kms);
    if (!opened) return opened.error();
    out.devices = std::move(*opened);
  }
  if (auto s = set_ir_mode(out.devices->gpio_lines(), true); !s) return s.error();
  return out;
}

}  // namespace touchshell::cli
