#pragma once
// The pulse that starts the exposure of every externally triggered camera at the same
// moment (board: camera_trigger). Frames of one pulse carry capture times within the
// sensors' trigger jitter of each other, where free-running cameras are up to a frame
// period apart.

#include <string>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"

namespace touchshell {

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
