#pragma once
// The daemon's test hooks: environment variables that make it misbehave on purpose, so that
// a test can watch it cope (a camera unplugged, the main loop hung, the button held).

#include <cstdlib>
#include <optional>
#include <string>

#include "touchshell/core/log.h"

namespace touchshell::app {

// The value of the test hook `name`, on a sim board only. A real box ignores the hooks, and
// says so in its log: a variable left in a unit's environment must not unplug a camera or
// hang the loop of a box in a hospital.
inline std::optional<std::string> sim_test_hook(const char* name, bool sim_board) {
  const char* value = std::getenv(name);
  if (value == nullptr) return std::nullopt;
  if (!sim_board) {
    log::category("daemon").warn("{}={} is ignored: the test hooks act on sim boards only", name, value);
    return std::nullopt;
  }
  return std::string(value);
}

}  // namespace touchshell::app
