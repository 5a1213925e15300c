#include "touchshell/eval/frame_set_timing.h"

#include <algorithm>
#include <limits>
#include <optional>

#include "touchshell/sense/frame_pairing.h"
#include "touchshell/sim/camera_clock.h"

namespace touchshell::eval {
namespace {

struct Arrival {
  Nanoseconds at, captured;
  size_t camera;
};

}  // namespace

FrameSetTiming measure_frame_set_timing(const SimCameraTiming& timing, const FrameSetTimingOptions& o) {
  // Every camera's frames for the run and a little past it, in arrival order.
  const uint64_t frames = o.sets + o.sets / 5 + 10;
  std::vector<Arrival> arrivals;
  for (size_t c = 0; c < o.cameras; ++c) {
    const sim::SimCameraClock clock(timing, c, o.cameras, o.fps, o.seed, o.triggered);
    for (uint64_t n = 0; n < frames; ++n) arrivals.push_back({clock.arrival(n, 0), clock.capture(n, 0), c});
  }
  std::stable_sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) { return a.at < b.at; });

  FrameSetTiming out;
  // By capture time: the pipeline's own queues and rules.
  {
    struct Stamp {
      Nanoseconds timestamp;
    };
    sense::FrameSetQueues<Stamp> queues(o.cameras, o.tolerance);
    std::vector<double> spreads;
    Nanoseconds free_at = std::numeric_limits<Nanoseconds>::min();
    for (const Arrival& a : arrivals) {
      if (spreads.size() >= o.sets) break;
      out.frames_dropped_by_capture_time += queues.push(a.camera, {a.captured});
      if (a.at < free_at) continue;  // busy: the frames wait (the next arrival after it looks again)
      out.frames_dropped_by_capture_time += queues.drop_late();
      if (!queues.all_have_frames()) continue;
      const auto set = queues.take_set();
      out.frames_dropped_by_capture_time += set.dropped;
      if (!set.whole()) ++out.sets_missing_a_camera;
      spreads.push_back(static_cast<double>(set.spread) * 1e-6);
      free_at = a.at + o.processing;
    }
    out.by_capture_time = sense::latency_stats(spreads);
  }
  // By arrival: each camera's newest frame in its slot; a set once every slot is full.
  {
    std::vector<std::optional<Nanoseconds>> slots(o.cameras);
    std::vector<double> spreads;
    Nanoseconds free_at = std::numeric_limits<Nanoseconds>::min();
    for (const Arrival& a : arrivals) {
      if (spreads.size() >= o.sets) break;
      slots[a.camera] = a.captured;
      if (a.at < free_at) continue;
      if (std::any_of(slots.begin(), slots.end(), [](const auto& s) { return !s; })) continue;
      Nanoseconds first = std::numeric_limits<Nanoseconds>::max(), last = std::numeric_limits<Nanoseconds>::min();
      for (auto& s : slots) {
        first = std::min(first, *s);
        last = std::max(last, *s);
        s.reset();
      }
      spreads.push_back(static_cast<double>(last - first) * 1e-6);
      free_at = a.at + o.processing;
    }
    out.by_arrival = sense::latency_stats(spreads);
  }
  return out;
}

}  // namespace touchshell::eval
