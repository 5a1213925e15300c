#pragma once
// Which frames of free-running cameras make one frame set. Each camera keeps its own pace, so
// the frames that arrive together were not captured together: taking each camera's newest
// frame puts up to a frame period between the frames of a set (a camera whose frame arrives
// just after the set was taken gives its previous one), and a touch that moves is then seen
// in two places. Pairing by capture time instead: the set's time is the newest frame of the
// camera that is furthest behind (every camera has a frame at or after it), and each camera
// gives its frame nearest to that time, if within the tolerance. Pure.

#include <optional>
#include <vector>

#include "touchshell/core/time.h"

namespace touchshell::sense {

struct FramePairing {
  Nanoseconds set_time = 0;
  // Per camera: the index in its waiting frames of the one that joins the set, or nullopt
  // when none is within the tolerance (the camera sits this set out; a later frame of it
  // stays for the next set).
  std::vector<std::optional<size_t>> chosen;
  // Per camera: how many of its waiting frames are older than the set and will never join
  // one (dropped).
  std::vector<size_t> stale;
  Nanoseconds spread = 0;  // newest minus oldest capture time of the frames that join
};

// `waiting[c]`: the capture times of camera c's frames not yet used, oldest first. A set is
// made once every camera has one (nullopt before). `tolerance`: half a frame period is the
// most that can be asked (further away, the camera's next or previous frame is nearer).
std::optional<FramePairing> pair_frames(const std::vector<std::vector<Nanoseconds>>& waiting, Nanoseconds tolerance);

// The spread of a set made of every camera's newest frame: what pairing by arrival gives.
Nanoseconds newest_frames_spread(const std::vector<std::vector<Nanoseconds>>& waiting);

}  // namespace touchshell::sense
