// This build has no ALSA.
#include <fmt/format.h>

#include "touchshell/hw/alsa_output.h"

namespace touchshell::hw {

Result<std::unique_ptr<AlsaOutput>> AlsaOutput::open(const std::string& device) {
  return make_error(fmt::format("audio {}: this build has no ALSA backend; install libasound2-dev (toolchain/setup-host.sh) and rebuild", device));
}

}  // namespace touchshell::hw
