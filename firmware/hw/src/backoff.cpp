#include "touchshell/hw/backoff.h"

#include <algorithm>
#include <cmath>

namespace touchshell::hw {

Nanoseconds ReconnectBackoff::next_delay() {
  const double delay = static_cast<double>(options_.first) * std::pow(options_.factor, tries_);
  ++tries_;
  return std::min(options_.ceiling, static_cast<Nanoseconds>(std::min(delay, 1e18)));
}

}  // namespace touchshell::hw
