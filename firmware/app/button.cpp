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

}  // namespace touchshell::app
