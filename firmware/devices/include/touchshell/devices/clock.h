#pragma once
// Time for devices and the loops that pace them (DESIGN.md §2: steady_clock nanoseconds).
//
// SteadyClock is real time, for the daemon. SteppedClock is for tests and offline runs: it
// moves only when someone sleeps on it, and then jumps to the wake-up time at once, so runs
// are exact (the same frames at the same timestamps) and as fast as the work allows.

#include <cstdint>
#include <mutex>

#include "touchshell/core/time.h"

namespace touchshell {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Nanoseconds now() const = 0;
  // Returns when now() >= t. Thread-safe.
  virtual void sleep_until(Nanoseconds t) = 0;
};

class SteadyClock final : public Clock {
 public:
  Nanoseconds now() const override;
  void sleep_until(Nanoseconds t) override;
};

class SteppedClock final : public Clock {
 public:
  explicit SteppedClock(Nanoseconds start = 0) : now_(start) {}
  Nanoseconds now() const override;
  // Advances the clock to t (never backwards) and returns at once.
  void sleep_until(Nanoseconds t) override;
  void advance(Nanoseconds dt) { sleep_until(now() + dt); }

 private:
  mutable std::mutex mutex_;
  Nanoseconds now_;
};


// The period of a rate, rounded to whole nanoseconds.
inline Nanoseconds period_of(double hz) {
  return static_cast<Nanoseconds>(static_cast<double>(kNanosecondsPerSecond) / hz + 0.5);
}

}  // namespace touchshell
