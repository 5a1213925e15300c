#pragma once
// A GPIO line by role (board file: ir_illuminator_N, ir_filter_N, recalibrate_button,
// status_led). "Active" is the logical state; the board's active_low maps it to the level.

#include <string>

#include "touchshell/core/result.h"

namespace touchshell {

class GpioLine {
 public:
  virtual ~GpioLine() = default;
  virtual const std::string& role() const = 0;
  // Outputs: drive the line. ir_filter_N active: the IR-pass filter is in the light path.
  virtual Status set_active(bool active) = 0;
  // Inputs and outputs: the line's logical state.
  virtual Result<bool> is_active() const = 0;
};

}  // namespace touchshell
