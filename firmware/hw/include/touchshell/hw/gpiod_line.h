#pragma once
// GPIO lines through libgpiod 1.6: outputs by role (IR lights, IR-cut filters, the status LED)
// driven to their logical level with the board's active_low applied by the kernel, and the
// recalibrate button as an input with edge events on both edges (the kernel stamps each edge
// on the monotonic clock, and reports the logical level after it).
//
// Threads: any, one call at a time per line.

#include <memory>

#include "touchshell/core/board.h"
#include "touchshell/devices/gpio_line.h"

namespace touchshell::hw {

enum class GpioDirection { output, input_with_edges };

// The direction a role needs: the button is an input, everything else an output.
GpioDirection direction_for_role(const std::string& role);

// Requests the line as `consumer` ("touchshelld", as gpioinfo shows it). Outputs start
// inactive (the safe level) and are put back there when the line is released. Errors name
// the role, the chip and the line. An error also when this build has no libgpiod.
Result<std::unique_ptr<GpioLine>> open_gpiod_line(const GpioLineConfig& config, const std::string& consumer);

}  // namespace touchshell::hw
