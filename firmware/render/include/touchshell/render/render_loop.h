#pragma once
// One render loop for every output (DESIGN.md §5, after kmscube): each frame it draws, then
// hands the frame to a pluggable present step (a KMS page flip, a read-back into the sim
// projector, a PNG dump), paced at the projector's refresh rate. A frame that finishes after
// its refresh is counted late and the loop skips to the next refresh instead of falling
// behind. The draw step takes the newest state (core/latest.h) and never waits for sensing.

#include <atomic>
#include <filesystem>
#include <functional>
#include <mutex>
#include <thread>

#include "touchshell/core/time.h"
#include "touchshell/render/gl_context.h"
#include "touchshell/render/projector_renderer.h"

namespace touchshell::render {

struct FrameInfo {
  uint64_t index = 0;        // counts frames drawn
  Nanoseconds deadline = 0;  // the refresh it is for
};

using DrawStep = std::function<Status(ProjectorRenderer&, const FrameInfo&)>;
using PresentStep = std::function<Status(ProjectorRenderer&, const FrameInfo&)>;

// Reads the frame back and gives it to `show` (the sim projector's ProjectorOutput::show).
PresentStep present_by_readback(std::function<Status(const cv::Mat&)> show);
// Writes each frame as <folder>/frame_<index>.png.
PresentStep present_to_png(std::filesystem::path folder);

struct RenderCounters {
  uint64_t frames = 0;  // presented
  uint64_t late = 0;    // presented after their refresh: a dropped refresh each
};

struct PacingClock {
  std::function<Nanoseconds()> now;
  std::function<void(Nanoseconds)> sleep_until;
};

class RenderLoop {
 public:
  RenderLoop(double refresh_hz, DrawStep draw, PresentStep present, PacingClock clock);
  ~RenderLoop();  // stops

  // `frames` frames on this thread, which holds the renderer's context.
  Status run(ProjectorRenderer& renderer, uint64_t frames);
  // On a render thread of its own, which makes the context and the renderer, runs `setup`
  // on it there (uploading the content), then draws until stop().
  Status start(VirtualProjector projector, std::function<Status(ProjectorRenderer&)> setup = {});
  void stop();
  RenderCounters counters() const;
  std::string last_error() const;

 private:
  Status frame(ProjectorRenderer& renderer, Nanoseconds& next);
  double refresh_hz_;
  DrawStep draw_;
  PresentStep present_;
  PacingClock clock_;
  mutable std::mutex mutex_;
  RenderCounters counters_;
  std::string last_error_;
  uint64_t index_ = 0;
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace touchshell::render
