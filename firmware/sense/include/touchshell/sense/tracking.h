#pragma once
// From touches per frame set to tracked touches with stable IDs and down, move and up
// events, smoothed by a 1€ filter (docs/sensing.md). Pure: frames' touches and timestamps
// in, events out; no threads, no clock.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/core/time.h"
#include "touchshell/sense/fusion.h"

namespace touchshell::sense {

// The 1€ filter (Casiez, Roussel and Vogel, CHI 2012): a low-pass filter whose cutoff rises
// with speed, so that a finger at rest does not jitter and a moving one does not lag. Written
// here because Debian packages no implementation; it is a few lines.
struct OneEuroOptions {
  double min_cutoff_hz = 1.5;      // the cutoff at rest: lower is steadier, with more lag
  double beta_per_mm = 0.2;        // cutoff added per mm/s of speed: higher lags less at speed
  double derivative_cutoff_hz = 2.0;  // the cutoff of the speed estimate itself
  Status check() const;
};

// One filter for one point in any number of coordinates. The cutoff follows the speed of
// the coordinates given to `filter` as `speed_from` (GFX3, in mm), and the same smoothing
// applies to the ones given as `follow` (PRO2), so both stay the same point.
class OneEuroFilter {
 public:
  explicit OneEuroFilter(OneEuroOptions options = {}) : options_(options) {}
  // dt_s > 0 after the first call; the first call passes the point through.
  void filter(Eigen::Vector3d& speed_from, Eigen::Vector2d& follow, double dt_s);
  Eigen::Vector3d velocity() const { return velocity_; }  // smoothed, per second
  Eigen::Vector2d follow_velocity() const { return follow_velocity_; }

 private:
  OneEuroOptions options_;
  bool started_ = false;
  Eigen::Vector3d value_ = Eigen::Vector3d::Zero(), raw_ = Eigen::Vector3d::Zero(), velocity_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d follow_value_ = Eigen::Vector2d::Zero(), follow_raw_ = Eigen::Vector2d::Zero(),
                  follow_velocity_ = Eigen::Vector2d::Zero();
};

enum class TouchPhase : uint8_t { down, move, up };
const char* to_string(TouchPhase phase);

struct TouchEvent {
  uint32_t id = 0;  // from 1, never reused while the tracker lives
  TouchPhase phase = TouchPhase::down;
  Nanoseconds timestamp = 0;  // of the frame set the touch was seen in
  Eigen::Vector2d pro2 = Eigen::Vector2d::Zero();  // smoothed
  Eigen::Vector3f gfx3 = Eigen::Vector3f::Zero();  // smoothed
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();
  Eigen::Vector2d pro2_velocity = Eigen::Vector2d::Zero();  // px/s
  Eigen::Vector3f gfx3_velocity = Eigen::Vector3f::Zero();  // mm/s
  uint8_t region = 0;
  double area_mm2 = 0;
  double confidence = 0;
  std::vector<int> cameras;  // that agreed on it
};

struct TrackerOptions {
  // A touch farther than this from a track's predicted position (in GFX3) cannot continue
  // it. Fingers of one hand are 15 mm apart or more; a drag at 500 mm/s moves 8 mm a frame
  // at 60 Hz, which the prediction takes out.
  double gate_mm = 12;
  // A track unseen for this many frame sets in a row ends (up): one missed frame does not
  // split a drag into two touches.
  int frames_to_up = 2;
  // A set that lacks the cameras that saw a track (left out of it: late, or fallen behind)
  // could not have seen it, and does not count; a track unseen for this long ends all the
  // same (its camera unplugged while the finger was down).
  double max_unseen_s = 0.25;
  OneEuroOptions smoothing;
  Status check() const;
};

// Which cameras a frame set holds.
struct SetCameras {
  uint32_t present = ~0u;  // bit c: camera c gave a frame
  int needed = 1;          // how many of a touch's cameras it takes to see it (fusion's min_cameras)
};

// Assigns each frame set's touches to the live tracks, nearest first within the gate, and
// gives down, move and up events. Greedy assignment over the sorted pairs is optimal when
// the gate is smaller than half the distance between touches, as it is for fingertips.
class TouchTracker {
 public:
  explicit TouchTracker(TrackerOptions options = {});
  // Timestamps must increase. Returns this frame set's events: moves, then downs, then ups.
  // `weak` candidates (Touch::can_continue) may continue a live track but start none.
  // A track goes unseen only in a set that holds enough of the cameras that saw it last.
  std::vector<TouchEvent> update(const std::vector<Touch>& touches, Nanoseconds timestamp, const std::vector<Touch>& weak = {},
                                 SetCameras cameras = {});
  // Every live track's latest state (a track that missed a frame keeps its last one).
  std::vector<TouchEvent> active() const;
  void reset();  // forgets every track without events (after a background re-capture)

 private:
  struct Track {
    TouchEvent state;
    OneEuroFilter filter;
    int missed = 0;  // sets in a row that could have seen it and did not
  };
  TrackerOptions options_;
  std::vector<Track> tracks_;
  uint32_t next_id_ = 1;
};

}  // namespace touchshell::sense
