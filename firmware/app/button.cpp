#include "touchshell/app/button.h"

namespace touchshell::app {

bool LongPressButton::sample(bool pressed, Nanoseconds t) {
  if (pressed != raw_) {
    raw_ = pressed;  // the level changed: it must now hold for the debounce time
    raw_since_ = t;
  }
  if (raw_ != stable_ && t - raw_since_ >= options_.debounce) {
    stable_ = raw_;
    if (stable_) {
      pressed_since_ = raw_since_;  // the press began when the level first went down
    } else {
      fired_ = false;  // released: the next long press may fire
    }
  }
  if (stable_ && !fired_ && t - pressed_since_ >= options_.long_press) {
    fired_ = true;
    return true;
  }
  return false;
}

bool LongPressButton::edges(std::span<const GpioEdge> edges, Nanoseconds now) {
  bool fired = false;
  for (const GpioEdge& e : edges) fired = sample(e.active, e.t) || fired;
  return sample(raw_, now) || fired;
}

const char* to_string(ButtonAction action) {
  switch (action) {
    case ButtonAction::none: return "none";
    case ButtonAction::long_press: return "long press";
    case ButtonAction::reset: return "reset";
  }
  return "?";
}

ButtonAction ButtonGestures::sample(bool pressed, Nanoseconds t) {
  raw_ = pressed;
  if (!started_) {
    started_ = true;
    held_at_start_ = pressed;
    start_ = t;
  }
  const bool fired = button_.sample(pressed, t);
  if (!held_at_start_) return fired ? ButtonAction::long_press : ButtonAction::none;
  if (button_.pressed()) {
    held_ = true;
    waiting_ = waiting_ || fired;  // a long press so far: it waits to see if it becomes a reset
    if (t - start_ >= reset_hold_) {
      held_at_start_ = false;  // the press has done its work; LongPressButton fires again only after a release
      return ButtonAction::reset;
    }
    return ButtonAction::none;
  }
  if (held_ || t - start_ >= options_.debounce) {  // let go (or a bounce at the start that never held)
    held_at_start_ = false;
    return waiting_ ? ButtonAction::long_press : ButtonAction::none;
  }
  return ButtonAction::none;
}

ButtonAction ButtonGestures::edges(std::span<const GpioEdge> edges, Nanoseconds now) {
  ButtonAction out = ButtonAction::none;
  for (const GpioEdge& e : edges) {
    if (const ButtonAction a = sample(e.active, e.t); a != ButtonAction::none) out = a;
  }
  if (const ButtonAction a = sample(raw_, now); a != ButtonAction::none) out = a;
  return out;
}

}  // namespace touchshell::app
