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
  Nanoseconds pressed_since() const { return pressed_since_; }  // while pressed()

 private:
  ButtonOptions options_;
  bool raw_ = false, stable_ = false, fired_ = false;
  Nanoseconds raw_since_ = 0, pressed_since_ = 0;
};

// What a press of the button asks for. A long press: a recalibration, or, while a first
// password waits for its setup code, the proof that someone is at the box. A press held
// through the start (someone holding the button while switching the box on) for
// reset_hold: the instructor password's reset. Such a press waits: let go between
// long_press and reset_hold, it is a long press. Pure, like LongPressButton.
enum class ButtonAction { none, long_press, reset };
const char* to_string(ButtonAction action);

class ButtonGestures {
 public:
  explicit ButtonGestures(ButtonOptions options = {}, Nanoseconds reset_hold = 10'000'000'000) : button_(options), options_(options), reset_hold_(reset_hold) {}
  // The first sample is the start: pressed then, it is a press held through the start (a
  // line with edge events: sample its level once first, as no edge tells of a press
  // begun before it was opened).
  ButtonAction sample(bool pressed, Nanoseconds t);
  ButtonAction edges(std::span<const GpioEdge> edges, Nanoseconds now);

 private:
  LongPressButton button_;
  ButtonOptions options_;
  Nanoseconds reset_hold_;
  bool started_ = false, held_at_start_ = false, held_ = false, waiting_ = false, raw_ = false;
  Nanoseconds start_ = 0;
};

}  // namespace touchshell::app
