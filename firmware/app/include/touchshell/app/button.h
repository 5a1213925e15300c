#pragma once
// The recalibrate button: debounced, and a long press only (about 2 s), so that a knock or a
// brush against the box cannot start a recalibration. Pure: samples or edges in, one event
// out when the press has been held long enough. The daemon samples the GPIO line (or feeds
// libgpiod's edge events) into it.

#include <span>

#include "touchshell/core/time.h"
#include "touchshell/devices/gpio_line.h"

namespace touchshell::app {

struct ButtonOptions {
  Nanoseconds debounce = 30'000'000;      // a level must hold this long to count
  Nanoseconds long_press = 2'000'000'000; // held pressed this long: the press fires
};

class LongPressButton {
 public:
  explicit LongPressButton(ButtonOptions options = {}) : options_(options) {}
  // The line's logical level (pressed or not) at time `t`; times never go back. True once
  // per press, when it has been held (debounced) for long_press. Releasing re-arms it.
  bool sample(bool pressed, Nanoseconds t);
  // A line with edge events: each edge at the kernel's time, then the level it left held
  // until `now`. True when the press fired on the way.
  bool edges(std::span<const GpioEdge> edges, Nanoseconds now);
  bool pressed() const { return stable_; }  // debounced

 private:
  ButtonOptions options_;
  bool raw_ = false, stable_ = false, fired_ = false;
  Nanoseconds raw_since_ = 0, pressed_since_ = 0;
};

}  // namespace touchshell::app
