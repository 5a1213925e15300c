#pragma once
// A GPIO line by role (board file: ir_illuminator_N, ir_filter_N, recalibrate_button,
// status_led). "Active" is the logical state; the board's active_low maps it to the level.

#include <string>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"

namespace touchshell {

// A change of an input's logical state, stamped by the kernel when it happened (steady-clock
// nanoseconds), not when it was read.
struct GpioEdge {
  Nanoseconds t = 0;
  bool active = false;  // the state after the edge
};

class GpioLine {
 public:
  virtual ~GpioLine() = default;
  virtual const std::string& role() const = 0;
  // Outputs: drive the line. ir_filter_N active: the IR-pass filter is in the light path.
  virtual Status set_active(bool active) = 0;
  // Inputs and outputs: the line's logical state.
  virtual Result<bool> is_active() const = 0;
  // Inputs with edge events (libgpiod): the edges since the last call, oldest first, without
  // waiting. Lines without events return none and are sampled through is_active().
  virtual bool has_edge_events() const { return false; }
  virtual std::vector<GpioEdge> take_edges() { return {}; }
};

}  // namespace touchshell
