#include "touchshell/devices/clock.h"

#include <chrono>
#include <thread>

namespace touchshell {

Nanoseconds SteadyClock::now() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void SteadyClock::sleep_until(Nanoseconds t) {
  std::this_thread::sleep_until(std::chrono::steady_clock::time_point(std::chrono::nanoseconds(t)));
}

Nanoseconds SteppedClock::now() const {
  std::lock_guard lock(mutex_);
  return now_;
}

void SteppedClock::sleep_until(Nanoseconds t) {
  std::lock_guard lock(mutex_);
  if (t > now_) now_ = t;
}

}  // namespace touchshell
