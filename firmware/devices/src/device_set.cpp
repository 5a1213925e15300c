#include "touchshell/devices/device_set.h"

namespace touchshell {

GpioLine* find_gpio_line(DeviceSet& devices, std::string_view role) {
  for (GpioLine* line : devices.gpio_lines()) {
    if (line->role() == role) return line;
  }
  return nullptr;
}

}  // namespace touchshell
