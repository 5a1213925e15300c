#include "touchshell/sense/tracking.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

namespace touchshell::sense {
namespace {

// The smoothing factor of a first-order low-pass filter at this cutoff and time step.
double smoothing_factor(double cutoff_hz, double dt_s) {
  const double tau = 1.0 / (2 * std::numbers::pi * cutoff_hz);
  return 1.0 / (1.0 + tau / dt_s);
}

}  // namespace

Status OneEuroOptions::check() const {
  if (!(min_cutoff_hz > 0) || !(beta_per_mm >= 0) || !(derivative_cutoff_hz > 0)) {
    return make_error("tracking: 1€ filter cutoffs must be above 0 Hz and beta at least 0");
  }
  return {};
}

void OneEuroFilter::filter(Eigen::Vector3d& speed_from, Eigen::Vector2d& follow, double dt_s) {
  if (!started_ || !(dt_s > 0)) {
    if (!started_) {
      value_ = raw_ = speed_from;
      follow_value_ = follow_raw_ = follow;
      started_ = true;
    }
    speed_from = value_;
    follow = follow_value_;
    return;
  }
  // The speed from successive raw points. The original takes the previous filtered point,
  // which overstates the speed while the filter lags; the tracker predicts with this speed.
  const double a_d = smoothing_factor(options_.derivative_cutoff_hz, dt_s);
  velocity_ = a_d * (speed_from - raw_) / dt_s + (1 - a_d) * velocity_;
  follow_velocity_ = a_d * (follow - follow_raw_) / dt_s + (1 - a_d) * follow_velocity_;
  raw_ = speed_from;
  follow_raw_ = follow;
  const double cutoff = options_.min_cutoff_hz + options_.beta_per_mm * velocity_.norm();
  const double a = smoothing_factor(cutoff, dt_s);
  value_ = a * speed_from + (1 - a) * value_;
  follow_value_ = a * follow + (1 - a) * follow_value_;
  speed_from = value_;
  follow = follow_value_;
}

const char* to_string(TouchPhase phase) {
  switch (phase) {
    case TouchPhase::down: return "down";
    case TouchPhase::move: return "move";
    case TouchPhase::up: return "up";
  }
  return "?";
}

Status TrackerOptions::check() const {
  if (!(gate_mm > 0) || frames_to_up < 1) return make_error("tracking: gate_mm must be above 0 and frames_to_up at least 1");
  if (!(max_unseen_s > 0)) return make_error("tracking: max_unseen_s must be above 0");
  return smoothing.check();
}

TouchTracker::TouchTracker(TrackerOptions options) : options_(options) {}

void TouchTracker::reset() { tracks_.clear(); }

std::vector<TouchEvent> TouchTracker::active() const {
  std::vector<TouchEvent> out;
  out.reserve(tracks_.size());
  for (const Track& t : tracks_) out.push_back(t.state);
  return out;
}

namespace {

// Whether a set with these cameras could have seen a track last seen by `seen_by`.
bool could_see(const std::vector<int>& seen_by, SetCameras cameras) {
  const auto present = std::count_if(seen_by.begin(), seen_by.end(), [&](int c) { return c >= 0 && c < 32 && (cameras.present >> c) & 1u; });
  return present >= std::min<std::ptrdiff_t>(cameras.needed, static_cast<std::ptrdiff_t>(seen_by.size()));
}

}  // namespace

std::vector<TouchEvent> TouchTracker::update(const std::vector<Touch>& strong, Nanoseconds timestamp, const std::vector<Touch>& weak,
                                             SetCameras cameras) {
  // The weak candidates come after the strong ones: only the pairs may use them.
  std::vector<Touch> touches = strong;
  touches.insert(touches.end(), weak.begin(), weak.end());
  const size_t strong_count = strong.size();
  const auto seconds_since_seen = [timestamp](const Track& tr) { return static_cast<double>(timestamp - tr.state.timestamp) * 1e-9; };
  // Every (track, touch) pair within the gate of the track's predicted position, nearest first.
  struct Pair {
    double distance;
    size_t track, touch;
  };
  std::vector<Pair> pairs;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Track& tr = tracks_[i];
    const double since_s = seconds_since_seen(tr);
    const Eigen::Vector3d predicted = tr.state.gfx3.cast<double>() + tr.filter.velocity() * since_s;
    for (size_t j = 0; j < touches.size(); ++j) {
      const double d = (touches[j].gfx3.cast<double>() - predicted).norm();
      if (d <= options_.gate_mm) pairs.push_back({d, i, j});
    }
  }
  std::sort(pairs.begin(), pairs.end(), [&](const Pair& a, const Pair& b) {
    const bool a_weak = a.touch >= strong_count, b_weak = b.touch >= strong_count;
    return a_weak != b_weak ? b_weak : a.distance < b.distance;
  });
  std::vector<int> touch_of_track(tracks_.size(), -1), track_of_touch(touches.size(), -1);
  for (const Pair& p : pairs) {
    if (touch_of_track[p.track] >= 0 || track_of_touch[p.touch] >= 0) continue;
    touch_of_track[p.track] = static_cast<int>(p.touch);
    track_of_touch[p.touch] = static_cast<int>(p.track);
  }

  auto take = [&](Track& tr, const Touch& t, TouchPhase phase, double step_s) {
    Eigen::Vector3d gfx3 = t.gfx3.cast<double>();
    Eigen::Vector2d pro2 = t.pro2;
    tr.filter.filter(gfx3, pro2, step_s);
    TouchEvent& e = tr.state;
    e.phase = phase;
    e.timestamp = timestamp;
    e.pro2 = pro2;
    e.gfx3 = gfx3.cast<float>();
    e.normal = t.normal;
    e.pro2_velocity = tr.filter.follow_velocity();
    e.gfx3_velocity = tr.filter.velocity().cast<float>();
    e.region = t.region;
    e.area_mm2 = t.area_mm2;
    e.confidence = t.confidence;
    e.cameras = t.cameras;
    tr.missed = 0;
  };

  std::vector<TouchEvent> moves, downs, ups;
  std::vector<Track> kept;
  kept.reserve(tracks_.size() + touches.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    Track& tr = tracks_[i];
    if (touch_of_track[i] >= 0) {
      take(tr, touches[static_cast<size_t>(touch_of_track[i])], TouchPhase::move, seconds_since_seen(tr));
      moves.push_back(tr.state);
      kept.push_back(std::move(tr));
      continue;
    }
    const bool seeable = could_see(tr.state.cameras, cameras);
    if (seeable) ++tr.missed;
    const double unseen_s = seconds_since_seen(tr);
    if (tr.missed >= options_.frames_to_up || (!seeable && unseen_s > options_.max_unseen_s)) {
      TouchEvent up = tr.state;
      up.phase = TouchPhase::up;
      up.timestamp = timestamp;
      ups.push_back(std::move(up));
    } else {
      kept.push_back(std::move(tr));  // alive, unseen this frame
    }
  }
  for (size_t j = 0; j < strong_count; ++j) {
    if (track_of_touch[j] >= 0) continue;
    Track tr{TouchEvent{}, OneEuroFilter(options_.smoothing), 0};
    tr.state.id = next_id_++;
    take(tr, touches[j], TouchPhase::down, 0);
    downs.push_back(tr.state);
    kept.push_back(std::move(tr));
  }
  tracks_ = std::move(kept);
  std::vector<TouchEvent> events = std::move(moves);
  events.insert(events.end(), downs.begin(), downs.end());
  events.insert(events.end(), ups.begin(), ups.end());
  return events;
}

}  // namespace touchshell::sense
