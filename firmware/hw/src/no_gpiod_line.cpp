// This build has no libgpiod.
#include <fmt/format.h>

#include "touchshell/hw/gpiod_line.h"

namespace touchshell::hw {

Result<std::unique_ptr<GpioLine>> open_gpiod_line(const GpioLineConfig& config, const std::string&) {
  return make_error(fmt::format("gpio {}: this build has no libgpiod backend; install libgpiod-dev (toolchain/setup-host.sh) and rebuild",
                                config.role));
}

}  // namespace touchshell::hw
