#pragma once
// The pulse that starts the exposure of every externally triggered camera at the same
// moment (board: camera_trigger). Frames of one pulse carry capture times within the
// sensors' trigger jitter of each other, where free-running cameras are up to a frame
// period apart.

#include <string>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"

namespace touchshell {

// The period of a pulse train at `hz`, when a pulse `pulse` long fits in it (longer than
// nothing, shorter than the period); else what is wrong, for the backend to name itself in.
// Pure: the sysfs PWM and the sim trigger check a rate and pulse by this one rule.
Result<Nanoseconds> trigger_period(double hz, Nanoseconds pulse);

class CameraTrigger {
 public:
  virtual ~CameraTrigger() = default;
  virtual const std::string& name() const = 0;
  // Pulses `hz` times a second, each pulse `pulse` long, until stop(); start() again
  // changes the rate.
  virtual Status start(double hz, Nanoseconds pulse) = 0;
  virtual void stop() = 0;
  virtual bool running() const = 0;
};

}  // namespace touchshell
