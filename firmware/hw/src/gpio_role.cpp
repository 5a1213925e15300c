#include "touchshell/hw/gpiod_line.h"

namespace touchshell::hw {

GpioDirection direction_for_role(const std::string& role) {
  return role == "recalibrate_button" ? GpioDirection::input_with_edges : GpioDirection::output;
}

}  // namespace touchshell::hw
