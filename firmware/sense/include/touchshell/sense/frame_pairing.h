#pragma once
// Which frames of free-running cameras make one frame set. Each camera keeps its own pace, so
// the frames that arrive together were not captured together: taking each camera's newest
// frame puts up to a frame period between the frames of a set (a camera whose frame arrives
// just after the set was taken gives its previous one), and a touch that moves is then seen
// in two places. Pairing by capture time instead: the set's time is the newest frame of the
// camera that is furthest behind (every camera has a frame at or after it), and each camera
// gives its frame nearest to that time, if within the tolerance. Pure.

#include <algorithm>
#include <deque>
#include <limits>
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

// Each camera's frames not yet in a set, and the rules that make sets of them: the sensing
// pipeline's, and the frame-set benchmark's (eval/frame_set_timing.h), which must be the
// same. `Frame` has a `timestamp` (its capture time). Not thread-safe: the caller locks.
template <class Frame>
class FrameSetQueues {
 public:
  static constexpr size_t kDepth = 4;  // a camera further ahead than this of the slowest is running away

  FrameSetQueues(size_t cameras, Nanoseconds tolerance)
      : tolerance_(tolerance), queues_(cameras), late_until_(cameras, kNever) {}

  size_t cameras() const { return queues_.size(); }
  bool has_frame(size_t camera) const { return !queues_[camera].empty(); }
  bool all_have_frames() const { return std::none_of(queues_.begin(), queues_.end(), [](const auto& q) { return q.empty(); }); }
  bool empty() const { return std::all_of(queues_.begin(), queues_.end(), [](const auto& q) { return q.empty(); }); }

  // Adds a frame; returns the frames dropped: the oldest of a full queue.
  uint64_t push(size_t camera, Frame frame) {
    auto& queue = queues_[camera];
    queue.push_back(std::move(frame));
    if (queue.size() <= kDepth) return 0;
    queue.pop_front();
    return 1;
  }

  // Drops the frames of cameras that sat the last set out captured by that set's time: they
  // came too late for it, and would hold every later set back by a frame. Returns how many.
  uint64_t drop_late() {
    uint64_t dropped = 0;
    for (size_t c = 0; c < queues_.size(); ++c) {
      while (!queues_[c].empty() && queues_[c].front().timestamp <= late_until_[c]) {
        queues_[c].pop_front();
        ++dropped;
      }
    }
    return dropped;
  }

  struct Set {
    std::vector<std::optional<Frame>> frames;  // per camera; nullopt: it sat the set out
    Nanoseconds set_time = 0, spread = 0;
    uint64_t dropped = 0;  // frames older than the set, never in one
    bool whole() const {
      return std::all_of(frames.begin(), frames.end(), [](const auto& f) { return f.has_value(); });
    }
  };

  // The set of the frames nearest in capture time (pair_frames) among the cameras that have
  // any; the others sit it out. Needs a frame of one camera at least. A camera that has
  // fallen further behind than the others keep frames sits out too (drop_fallen_behind).
  Set take_set() {
    const uint64_t fallen_behind = drop_fallen_behind();
    present_.clear();
    waiting_.resize(queues_.size());
    size_t k = 0;
    for (size_t c = 0; c < queues_.size(); ++c) {
      if (queues_[c].empty()) continue;
      present_.push_back(c);
      waiting_[k].clear();
      for (const Frame& f : queues_[c]) waiting_[k].push_back(f.timestamp);
      ++k;
    }
    waiting_.resize(k);  // the buffers kept are reused by the next set
    const FramePairing pairing = *pair_frames(waiting_, tolerance_);
    Set set;
    set.dropped = fallen_behind;
    set.frames.resize(queues_.size());
    set.set_time = pairing.set_time;
    set.spread = pairing.spread;
    // Until a camera joins a set again, its frames up to this set's time are late.
    for (auto& late : late_until_) late = std::max(late, pairing.set_time + tolerance_);
    for (size_t i = 0; i < present_.size(); ++i) {
      auto& queue = queues_[present_[i]];
      queue.erase(queue.begin(), queue.begin() + static_cast<long>(pairing.stale[i]));
      set.dropped += pairing.stale[i];
      if (!pairing.chosen[i]) continue;
      late_until_[present_[i]] = kNever;
      set.frames[present_[i]] = std::move(queue.front());
      queue.pop_front();
    }
    return set;
  }

 private:
  // A camera whose newest frame is older, by more than the tolerance, than everything the
  // others keep, while their queues are full, has fallen further behind than they keep (its
  // capture thread was starved): a set at its time would be of it alone, and a touch that
  // takes two cameras to see would go unseen and end. Its frames are stale instead, and the
  // others make the set. Returns how many were dropped.
  uint64_t drop_fallen_behind() {
    uint64_t dropped = 0;
    for (size_t c = 0; c < queues_.size(); ++c) {
      if (queues_[c].empty()) continue;
      const Nanoseconds newest = queues_[c].back().timestamp;
      bool behind = false, alone = true;
      for (size_t d = 0; d < queues_.size(); ++d) {
        if (d == c || queues_[d].empty()) continue;
        behind = true;
        if (queues_[d].size() < kDepth || queues_[d].front().timestamp <= newest + tolerance_) alone = false;
      }
      if (!behind || !alone) continue;
      dropped += queues_[c].size();
      queues_[c].clear();
    }
    return dropped;
  }

  static constexpr Nanoseconds kNever = std::numeric_limits<Nanoseconds>::min();
  Nanoseconds tolerance_;
  std::vector<std::deque<Frame>> queues_;
  std::vector<Nanoseconds> late_until_;  // a frame of the camera captured by then is late
  std::vector<size_t> present_;
  std::vector<std::vector<Nanoseconds>> waiting_;
};

}  // namespace touchshell::sense
