#pragma once
// The devices a board file describes, opened: its cameras, its projector, its GPIO lines and
// the clock their timestamps are on. The daemon and training program against this, so that
// the simulated rig (firmware/sim) and the real backends (firmware/hw) take one code path
// (DESIGN.md §3, rule 2).
//
// Threads: camera(i).next_frame() from one thread per camera; the rest from any thread.

#include <vector>

#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/camera_trigger.h"
#include "touchshell/devices/checkerboard_jig.h"
#include "touchshell/devices/clock.h"
#include "touchshell/devices/gpio_line.h"
#include "touchshell/devices/projector_output.h"

namespace touchshell {

class DeviceSet {
 public:
  virtual ~DeviceSet() = default;
  // Every camera, in the board's order.
  virtual std::vector<CameraSource*> camera_sources() = 0;
  virtual ProjectorOutput& projector() = 0;
  // Every line, in the board's order.
  virtual std::vector<GpioLine*> gpio_lines() = 0;
  virtual Clock& clock() = 0;
  // The checkerboard jig of camera calibration when the board has one as a device (the
  // simulated bench moves its board by itself); null where a person holds the board.
  virtual CheckerboardJig* calibration_jig() { return nullptr; }
  // The pulse of the externally triggered cameras (board: camera_trigger); null when the
  // cameras run free. Opening the devices starts it (open_board_devices).
  virtual CameraTrigger* camera_trigger() { return nullptr; }
};

// The line with this role, or null when the board has none.
GpioLine* find_gpio_line(DeviceSet& devices, std::string_view role);

}  // namespace touchshell
