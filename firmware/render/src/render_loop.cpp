#include "touchshell/render/render_loop.h"

#include <fmt/format.h>

#include <cmath>
#include <future>
#include <opencv2/imgcodecs.hpp>

namespace touchshell::render {

PresentStep present_by_readback(std::function<Status(const cv::Mat&)> show) {
  return [show = std::move(show)](ProjectorRenderer& r, const FrameInfo&) -> Status {
    auto image = r.read_back();
    if (!image) return image.error();
    return show(*image);
  };
}

PresentStep present_to_png(std::filesystem::path folder) {
  return [folder = std::move(folder)](ProjectorRenderer& r, const FrameInfo& f) -> Status {
    auto image = r.read_back();
    if (!image) return image.error();
    const std::filesystem::path file = folder / fmt::format("frame_{:06d}.png", f.index);
    if (!cv::imwrite(file.string(), *image)) return make_error(fmt::format("{}: cannot write the frame", file.string()));
    return {};
  };
}

RenderLoop::RenderLoop(double refresh_hz, DrawStep draw, PresentStep present, PacingClock clock)
    : refresh_hz_(refresh_hz), draw_(std::move(draw)), present_(std::move(present)), clock_(std::move(clock)) {}

RenderLoop::~RenderLoop() { stop(); }

Status RenderLoop::frame(ProjectorRenderer& renderer, Nanoseconds& next) {
  const Nanoseconds period = static_cast<Nanoseconds>(std::llround(1e9 / refresh_hz_));
  const FrameInfo info{index_++, next};
  if (auto s = draw_(renderer, info); !s) return s;
  if (auto s = present_(renderer, info); !s) return s;
  const Nanoseconds done = clock_.now();
  const bool late = done > info.deadline;
  {
    std::lock_guard lock(mutex_);
    ++counters_.frames;
    if (late) ++counters_.late;
  }
  if (!late) {
    clock_.sleep_until(info.deadline);  // the refresh this frame is for
    next = info.deadline + period;
  } else {
    // The next refresh still ahead: a late frame does not make the next ones late too.
    next = info.deadline + ((done - info.deadline) / period + 1) * period;
  }
  return {};
}

Status RenderLoop::run(ProjectorRenderer& renderer, uint64_t frames) {
  if (!(refresh_hz_ > 0)) return make_error("render: the refresh rate must be above 0 Hz");
  Nanoseconds next = clock_.now() + static_cast<Nanoseconds>(std::llround(1e9 / refresh_hz_));
  for (uint64_t k = 0; k < frames; ++k) {
    if (auto s = frame(renderer, next); !s) return s;
  }
  return {};
}

Status RenderLoop::start(VirtualProjector projector, std::function<Status(ProjectorRenderer&)> setup) {
  if (thread_.joinable()) return make_error("render: the loop is already running");
  if (!(refresh_hz_ > 0)) return make_error("render: the refresh rate must be above 0 Hz");
  stopping_ = false;
  std::promise<Status> started;
  auto ready = started.get_future();
  thread_ = std::thread([this, projector, setup = std::move(setup), started = std::move(started)]() mutable {
    // The context is current on this thread only: it is made, used and destroyed here.
    auto context = GlContext::create_offscreen();
    if (!context) return started.set_value(context.error());
    auto renderer = ProjectorRenderer::create(projector);
    if (!renderer) return started.set_value(renderer.error());
    if (setup) {
      if (auto s = setup(**renderer); !s) return started.set_value(s);
    }
    started.set_value(Status{});
    Nanoseconds next = clock_.now() + static_cast<Nanoseconds>(std::llround(1e9 / refresh_hz_));
    while (!stopping_) {
      if (auto s = frame(**renderer, next); !s) {
        std::lock_guard lock(mutex_);
        last_error_ = s.error().message;
        return;  // the owner sees last_error() and restarts or reports
      }
    }
  });
  return ready.get();
}

void RenderLoop::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
}

RenderCounters RenderLoop::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::string RenderLoop::last_error() const {
  std::lock_guard lock(mutex_);
  return last_error_;
}

}  // namespace touchshell::render
