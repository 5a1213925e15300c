#include "touchshell/sim/camera_clock.h"

#include "splitmix.h"
#include "touchshell/devices/clock.h"

#include <algorithm>
#include <cmath>

namespace touchshell::sim {

SimCameraClock::SimCameraClock(const SimCameraTiming& timing, size_t index, size_t count, double fps, uint64_t seed, bool triggered)
    : timing_(timing), index_(index), triggered_(triggered), seed_(seed) {
  // Camera k's share of a spread: 0 for the first, all of it for the last.
  const double share = count > 1 ? static_cast<double>(index) / static_cast<double>(count - 1) : 0.0;
  const bool free = !triggered;
  const double drift = free ? timing.drift_ppm * (2 * share - 1) * 1e-6 : 0.0;
  // The board's period rounded as everywhere else (period_of), so that cameras in step keep
  // exactly the timestamps they always had.
  period_ = static_cast<double>(period_of(fps)) * (1 + drift);
  phase_ = free ? static_cast<Nanoseconds>(std::llround(timing.phase_spread_ms * share * 1e6)) : 0;
  delivery_ = static_cast<Nanoseconds>(std::llround(timing.delivery_skew_ms * share * 1e6));
}

double SimCameraClock::unit(uint64_t sequence, uint64_t stream) const {
  const uint64_t h = splitmix64(seed_ ^ splitmix64(stream ^ splitmix64(index_ * 0x1000193ull + sequence)));
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

Nanoseconds SimCameraClock::capture(uint64_t sequence, Nanoseconds t0) const {
  Nanoseconds t = t0 + phase_ + static_cast<Nanoseconds>(std::llround(static_cast<double>(sequence) * period_));
  if (triggered_ && timing_.trigger_jitter_us > 0) {
    t += static_cast<Nanoseconds>(std::llround((2 * unit(sequence, 0x7419) - 1) * timing_.trigger_jitter_us * 1e3));
  }
  return t;
}

Nanoseconds SimCameraClock::arrival(uint64_t sequence, Nanoseconds t0) const {
  const auto jitter = static_cast<Nanoseconds>(std::llround(unit(sequence, 0xDE11) * timing_.delivery_jitter_ms * 1e6));
  return capture(sequence, t0) + delivery_ + jitter;
}

}  // namespace touchshell::sim
