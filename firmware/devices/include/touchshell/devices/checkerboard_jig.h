#pragma once
// The printed checkerboard of factory camera calibration, put in front of the cameras one
// pose at a time, or moved by hand while a live capture watches: on a real bench by a
// technician (no device: the cameras see them), in the simulator by the rig's jig.

#include "touchshell/core/calibration_target.h"
#include "touchshell/core/result.h"

namespace touchshell {

class CheckerboardJig {
 public:
  virtual ~CheckerboardJig() = default;
  virtual CheckerboardSpec spec() const = 0;
  virtual int pose_count() const = 0;
  // Returns when the board is at pose `index` (0 .. pose_count() - 1) and still.
  virtual Status present(int index) = 0;
  // Hands the board to someone who moves it in front of the cameras from now on, holding it
  // still now and then, until remove(): what the live, guided capture watches.
  virtual Status start_moving() { return make_error("this checkerboard jig only presents poses one at a time"); }
  // Takes the board away (and puts the shell back).
  virtual Status remove() = 0;
};

}  // namespace touchshell
