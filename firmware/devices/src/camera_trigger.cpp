#include "touchshell/devices/camera_trigger.h"

#include <fmt/format.h>

#include <cmath>

#include "touchshell/devices/clock.h"

namespace touchshell {

Result<Nanoseconds> trigger_period(double hz, Nanoseconds pulse) {
  if (!(hz > 0) || !std::isfinite(hz)) return make_error(fmt::format("a rate of {} Hz cannot be pulsed", hz));
  const Nanoseconds period = period_of(hz);
  if (pulse <= 0 || pulse >= period) {
    return make_error(fmt::format("a {} us pulse does not fit in the {} ns period of {} Hz", static_cast<double>(pulse) * 1e-3, period, hz));
  }
  return period;
}

}  // namespace touchshell
