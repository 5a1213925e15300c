#pragma once
// How long to wait before the next try to reopen a device that went away (a camera pulled
// from its USB port): short at first, so that a glitch costs little, then doubling up to a
// ceiling, so that a camera that stays unplugged is not hammered. Pure.

#include "touchshell/core/time.h"

namespace touchshell::hw {

struct BackoffOptions {
  Nanoseconds first = 100'000'000;   // 0.1 s
  double factor = 2;
  Nanoseconds ceiling = 2'000'000'000;  // 2 s: a replugged camera is back within this
};

class ReconnectBackoff {
 public:
  explicit ReconnectBackoff(BackoffOptions options = {}) : options_(options) {}
  // The wait before the next try: first, first*factor, ... up to the ceiling.
  Nanoseconds next_delay();
  // After a success: the next failure starts from `first` again.
  void reset() { tries_ = 0; }
  int tries() const { return tries_; }

 private:
  BackoffOptions options_;
  int tries_ = 0;
};

}  // namespace touchshell::hw
