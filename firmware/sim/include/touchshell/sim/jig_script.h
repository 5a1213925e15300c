#pragma once
// The scripted person of the simulated bench (#19 item 3): someone holding the printed board
// in front of the cameras, as a technician does for the guided camera calibration. They go
// through the jig's poses one after another, hold each still for a while (but for a slight
// tremor), move smoothly to the next, and now and then hold the board pushed toward the
// edge of the view, where cameras see it only partly. After the last pose they start again,
// holding each pose a little differently this time.
// Pure: poses in, where the board is at a time out.

#include <vector>

#include "touchshell/core/rigid_transform.h"
#include "touchshell/core/time.h"

namespace touchshell::sim {

struct JigScriptOptions {
  Nanoseconds hold = 800'000'000;  // each pose held this long
  Nanoseconds move = 600'000'000;  // and reached over this long, easing in and out
  int edge_every = 4;              // after every 4th pose, one more hold pushed toward the edge
  double edge_shift_mm = 45;       // how far that hold is pushed, sideways in the rig frame
  double tremor_mm = 0.01;         // the hand's tremor while holding (amplitude, a few Hz)
  // Each pass after the first holds every pose a little differently: turned by this much
  // about an axis that changes from pass to pass, and moved by up to this much.
  double pass_turn_deg = 6;
  double pass_shift_mm = 8;
};

struct JigScriptState {
  Rigid3d rig_from_board;
  bool held = false;  // a hold: still but for the tremor
  bool edge = false;  // a hold pushed toward the edge of the view
  int pose = -1;      // the jig pose held or moved toward
};

class JigScript {
 public:
  // `poses`: the jig's, rig_from_board. Empty poses: the board is never anywhere (at() is
  // the identity, not held).
  explicit JigScript(std::vector<Rigid3d> poses, JigScriptOptions options = {});
  // Where the board is `since_start` after the person took it (negative: the start).
  JigScriptState at(Nanoseconds since_start) const;
  // One pass through every pose.
  Nanoseconds period() const;

 private:
  struct Stop {
    Rigid3d rig_from_board;
    bool edge = false;
    int pose = 0;
  };
  Rigid3d pass_offset(Nanoseconds pass) const;
  std::vector<Stop> stops_;
  JigScriptOptions options_;
};

}  // namespace touchshell::sim
