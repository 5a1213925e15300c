#include "board_devices.h"

#include "touchshell/app/board_device_set.h"
#include "touchshell/app/kms_projector.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/hw/hardware_devices.h"

namespace touchshell::cli {

Result<CaptureDevices> open_board_devices(const Board& board, Clock& clock, ProjectorUse projector) {
  auto opened = app::open_board_devices(board, clock,
                                        projector == ProjectorUse::patterns ? hw::KmsProjectorFactory(app::open_kms_projector)
                                                                            : hw::KmsProjectorFactory(hw::offscreen_in_place_of_kms));
  if (!opened) return opened.error();
  return std::move(*opened);
}

Result<CaptureDevices> open_capture_devices(const Board& board, Clock& clock) {
  auto out = open_board_devices(board, clock, ProjectorUse::none);
  if (!out) return out;
  if (auto s = set_ir_mode(out->devices->gpio_lines(), true); !s) return s.error();
  if (auto s = apply_camera_profiles(out->devices->camera_sources(), board.cameras, CameraMode::sensing); !s) return s.error();
  return out;
}

}  // namespace touchshell::cli
