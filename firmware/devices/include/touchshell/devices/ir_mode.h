#pragma once
// Switching a rig between its two optical modes over GPIO, by role: IR (training: every
// ir_filter_N in the light path, every ir_illuminator_N on) and visible (calibration: filters
// out, IR light off). Lines with other roles are left alone.

#include <span>

#include "touchshell/devices/gpio_line.h"

namespace touchshell {

// Sets every line; on the first failure, returns it (naming the role) with the lines before
// it already switched.
Status set_ir_mode(std::span<GpioLine* const> lines, bool ir);

}  // namespace touchshell
