#include "touchshell/devices/ir_mode.h"

#include <fmt/format.h>

namespace touchshell {

Status set_ir_mode(std::span<GpioLine* const> lines, bool ir) {
  for (GpioLine* line : lines) {
    const std::string& role = line->role();
    if (role.rfind("ir_filter_", 0) != 0 && role.rfind("ir_illuminator_", 0) != 0) continue;
    if (auto status = line->set_active(ir); !status) {
      return make_error(fmt::format("gpio {}: {}", role, status.error().message));
    }
  }
  return {};
}

}  // namespace touchshell
