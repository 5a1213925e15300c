#pragma once
// Sensing at run time: one capture thread per camera, one fusion thread, and the event bus
// (DESIGN.md §2). Each camera's frames wait in a short queue, and a frame set is made of
// the frames nearest in capture time (frame_pairing.h), not of whatever arrived last: free-
// running cameras are out of step. A frame older than the set it could have joined, or
// pushed out of a full queue, is dropped and counted, so sensing never falls behind the
// cameras. Latency, from a frame set's timestamp to its event, and each set's time spread
// are measured on every frame set and exposed as p50 and p99.
//
// Sensing may not use the devices layer, so a camera comes in as a function that blocks
// until its next frame; the daemon wraps CameraSource::next_frame in it.

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

#include "touchshell/core/event_bus.h"
#include "touchshell/sense/engine.h"
#include "touchshell/sense/frame_pairing.h"

namespace touchshell::sense {

struct TimedFrame {
  cv::Mat image;              // CV_8UC1
  Nanoseconds timestamp = 0;  // capture time, on the pipeline's clock
};

struct LatencyStats {
  double p50_ms = 0, p99_ms = 0, max_ms = 0;
  size_t samples = 0;  // over the most recent frame sets (at most 2,048)
};

struct PipelineCounters {
  uint64_t frame_sets = 0;       // processed
  uint64_t frames_dropped = 0;   // never in a set: older than the set they could have joined, or pushed out of a full queue
  uint64_t capture_errors = 0;
  uint64_t processing_errors = 0;
};

class SensingPipeline {
 public:
  using Grabber = std::function<Result<TimedFrame>()>;  // blocks until the next frame
  using Now = std::function<Nanoseconds()>;             // the cameras' clock

  // Unless the engine has a background already, the first background_frames frame sets
  // become the background: no touch may be present then (the appliance shows "hands off"
  // while it learns).
  // `pairing_tolerance`: how far from a set's time a camera's frame may be and still join it
  // (half the cameras' frame period).
  SensingPipeline(SensingEngine engine, Now now, Nanoseconds pairing_tolerance = kDefaultPairingTolerance);
  static constexpr Nanoseconds kDefaultPairingTolerance = 8'333'333;  // half a frame at 60 fps
  ~SensingPipeline();  // stops
  SensingPipeline(const SensingPipeline&) = delete;
  SensingPipeline& operator=(const SensingPipeline&) = delete;

  EventBus<FrameSetResult>& bus() { return bus_; }

  // Starts the fusion thread and one capture thread per grabber (none: frames come by push()).
  Status start(std::vector<Grabber> grabbers);
  void stop();  // joins every thread; grabbers must return (a camera stop() makes them)

  // Hands camera `camera`'s frame to its queue. Thread-safe; capture threads call it.
  void push(int camera, TimedFrame frame);
  // The next background_frames frame sets are learnt as the new background.
  void recapture_background();
  bool learning_background() const;

  // Nothing waiting in a queue and no frame set being learnt, sensed or published: every
  // frame pushed so far has been used or dropped. A partial set (a camera that stopped) is
  // waiting until the other frames come or the camera is left out. Tests wait on this rather
  // than on a time, which an emulator or a loaded machine stretches.
  bool idle() const;
  LatencyStats latency() const;
  // The time between the first and the last capture of each recent frame set's frames.
  LatencyStats set_spread() const;
  PipelineCounters counters() const;
  std::string last_error() const;

 private:
  void fusion_loop();
  void capture_loop(int camera, Grabber grabber);
  void note_error(const std::string& message);

  SensingEngine engine_;
  Now now_;
  EventBus<FrameSetResult> bus_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  // Each camera's frames not yet in a set, oldest first, and the rules that make the sets.
  FrameSetQueues<TimedFrame> queues_;
  bool stopping_ = false, learning_ = true;
  bool busy_ = false;  // the fusion thread holds a frame set it has not finished with
  // A camera silent this long while others deliver is left out of the frame set.
  static constexpr Nanoseconds kMissingCameraAfter = 250'000'000;
  std::vector<Nanoseconds> last_delivery_;  // each camera's newest frame's timestamp
  std::vector<std::vector<cv::Mat>> learning_frames_;
  uint64_t learning_generation_ = 0;  // counts re-captures asked for
  std::vector<double> latencies_ms_, spreads_ms_;  // rings, written together
  size_t latency_next_ = 0;
  PipelineCounters counters_;
  std::string last_error_;
  std::thread fusion_thread_;
  std::vector<std::thread> capture_threads_;
};

// The pairing tolerance for cameras at these rates: half the slowest one's frame period
// (pure; no rates gives the default).
Nanoseconds pairing_tolerance(const std::vector<double>& camera_fps);

// p50, p99 and max of a set of latencies (pure; empty gives zeros).
LatencyStats latency_stats(std::vector<double> latencies_ms);

}  // namespace touchshell::sense
