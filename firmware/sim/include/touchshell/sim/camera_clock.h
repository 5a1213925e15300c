#pragma once
// When sim camera k of n captures its frame number s and when it delivers it, from the
// board's sim.camera_timing (board.h): the phase and rate of a free-running camera, or the
// pulse of a triggered one (its camera_trigger's, t0 the first) with the sensor's jitter,
// then the camera's own delivery latency. Pure: the same timing, index, count, rate and
// seed give the same times, so the
// sim cameras and the frame-set benchmark agree.

#include <cstdint>

#include "touchshell/core/board.h"
#include "touchshell/core/time.h"

namespace touchshell::sim {

class SimCameraClock {
 public:
  SimCameraClock(const SimCameraTiming& timing, size_t index, size_t count, double fps, uint64_t seed, bool triggered);
  // The capture time (mid-exposure) of frame `sequence`, for a stream that started at `t0`
  // (a frame boundary of the board's rate).
  Nanoseconds capture(uint64_t sequence, Nanoseconds t0) const;
  // When that frame reaches the reader: its capture plus the camera's latency.
  Nanoseconds arrival(uint64_t sequence, Nanoseconds t0) const;

 private:
  double unit(uint64_t sequence, uint64_t stream) const;  // [0, 1), fixed by (seed, index, sequence)

  SimCameraTiming timing_;
  size_t index_;
  bool triggered_;
  double period_;      // ns, this camera's own (drift included)
  Nanoseconds phase_;  // ns after t0
  Nanoseconds delivery_;
  uint64_t seed_;
};

}  // namespace touchshell::sim
