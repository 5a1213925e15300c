#include "touchshell/hw/libcamera_camera.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "touchshell/core/log.h"
#include "touchshell/hw/v4l2_format.h"

namespace touchshell::hw {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("libcamera");
  return l;
}

// Whether libcamera has no camera the board's `device` could name: the camera is away (not
// plugged in, not probed yet), which start() waits out. A name that matches but is ambiguous
// or out of range is a board error instead.
bool names_no_camera(const std::vector<LibcameraCameraInfo>& cameras, const std::string& device) {
  const std::string model = device.substr(0, device.rfind('#'));
  return std::none_of(cameras.begin(), cameras.end(),
                      [&](const LibcameraCameraInfo& c) { return c.id == device || c.model == model; });
}

std::string describe_controls(const CameraControls& c) {
  return c.gain ? fmt::format("exposure {:g} us, gain {:g}", c.exposure_us, *c.gain) : fmt::format("exposure {:g} us", c.exposure_us);
}

}  // namespace

LibcameraCamera::LibcameraCamera(LibcameraCameraOptions options, std::shared_ptr<LibcameraSystem> system, Clock& clock)
    : options_(std::move(options)), system_(std::move(system)), clock_(clock), backoff_(options_.backoff) {}

LibcameraCamera::~LibcameraCamera() { stop(); }

std::string LibcameraCamera::where() const {
  return camera_ ? fmt::format("camera {} ('{}')", options_.name, camera_->id) : fmt::format("camera {} ('{}')", options_.name, options_.device);
}

Result<LibcameraCamera::Opened> LibcameraCamera::open_and_stream() {
  const std::vector<LibcameraCameraInfo> cameras = system_->cameras();
  if (names_no_camera(cameras, options_.device)) return Opened::absent;
  auto found = find_libcamera_camera(cameras, options_.device, options_.name);
  if (!found) return found.error();
  camera_ = *found;
  auto asked = choose_libcamera_stream(*camera_, options_.size, options_.buffers, options_.name);
  if (!asked) return asked.error();
  auto session = system_->acquire(camera_->id);
  if (!session) return make_error(fmt::format("{}: cannot acquire it: {}", where(), session.error().message));
  auto granted = (*session)->configure(*asked);
  if (!granted) return make_error(fmt::format("{}: configuring {} {} {}x{}: {}", where(), to_string(asked->role), asked->pixel_format,
                                              asked->size.width, asked->size.height, granted.error().message));
  auto accepted = accept_libcamera_stream(*asked, *granted, options_.name);
  if (!accepted) return accepted.error();
  if (!accepted->empty()) logger().info("{}: libcamera adjusted the stream: {}", where(), *accepted);
  auto controls = libcamera_controls_for(controls_ ? &*controls_ : nullptr, options_.fps, *camera_, options_.name);
  if (!controls) return controls.error();
  if (auto s = (*session)->start(*controls); !s) return make_error(fmt::format("{}: cannot start: {}", where(), s.error().message));
  session_ = std::move(*session);
  granted_ = *granted;
  grey_fourcc_ = libcamera_grey_fourcc(granted->pixel_format);
  first_of_stream_ = true;
  logged_applied_ = false;
  frames_unsettled_ = 0;
  queued_controls_.reset();
  logger().info("{}: {} stream {} {}x{} at {:g} fps, {} buffers{}", where(), to_string(asked->role), granted->pixel_format,
                granted->size.width, granted->size.height, options_.fps, granted->buffers,
                controls_ ? ", " + describe_controls(*controls_) + " asked" : std::string());
  return Opened::streaming;
}

void LibcameraCamera::close_session() {
  session_.reset();  // stops the camera, frees its buffers, releases it
  pending_.clear();
  queued_controls_.reset();
}

Status LibcameraCamera::start() {
  if (started_) return {};
  next_sequence_ = 0;
  last_timestamp_ = 0;
  dropped_ = 0;
  backoff_.reset();
  auto opened = open_and_stream();
  if (!opened) {
    close_session();
    return opened.error();  // it is there but not usable: the board or the camera is wrong
  }
  if (*opened == Opened::absent) {
    next_attempt_ = clock_.now() + backoff_.next_delay();
    logger().warn("{}: libcamera has no such camera (yet); waiting for it", where());
  }
  started_ = true;
  return {};
}

void LibcameraCamera::stop() {
  close_session();
  started_ = false;
}

Error LibcameraCamera::lost(const std::string& what) {
  close_session();
  const Nanoseconds delay = backoff_.next_delay();
  next_attempt_ = clock_.now() + delay;
  logger().warn("{}: {}; reopening in {:.1f} s", where(), what, static_cast<double>(delay) / 1e9);
  return make_error(fmt::format("{}: {}", where(), what));
}

Frame LibcameraCamera::to_frame(const LibcameraCompletion& completion, const cv::Mat& image) {
  const Nanoseconds period = period_of(options_.fps);
  Frame frame;
  frame.timestamp = libcamera_capture_time(completion.metadata, completion.buffer_timestamp_ns, period, clock_.now());
  if (first_of_stream_) {
    // A new stream (the start, or a reopen): the sensor's count restarts. The frames missed
    // meanwhile are counted from the time that passed.
    first_of_stream_ = false;
    uint64_t missed = 0;
    if (next_sequence_ > 0 && frame.timestamp > last_timestamp_) {
      missed = static_cast<uint64_t>(std::max<long long>(0, std::llround(static_cast<double>(frame.timestamp - last_timestamp_) / period) - 1));
    }
    frame.sequence = next_sequence_ + missed;
  } else {
    const uint64_t missed = frames_missed(last_sensor_sequence_, completion.sequence);
    dropped_ += missed;
    frame.sequence = next_sequence_ + missed;
  }
  last_sensor_sequence_ = completion.sequence;
  next_sequence_ = frame.sequence + 1;
  last_timestamp_ = frame.timestamp;
  frame.image = image;
  if (controls_) {
    if (auto applied = applied_controls(completion.metadata, *controls_)) {
      applied_ = applied;
      // Said once a stream: when the frames show the profile, or what they show instead once
      // a sensor's control delay is long past.
      if (!logged_applied_ && (controls_settled(*applied, *controls_) || ++frames_unsettled_ >= options_.settle_frames)) {
        logged_applied_ = true;
        if (controls_settled(*applied, *controls_)) {
          logger().info("{}: auto modes off, the pipeline applies {} ({} asked)", where(), describe_controls(*applied), describe_controls(*controls_));
        } else {
          logger().warn("{}: asked {}, the pipeline applies {} (it clamps to the sensor's range)", where(), describe_controls(*controls_),
                        describe_controls(*applied));
        }
      }
    }
  }
  return frame;
}

Result<LibcameraCamera::Taken> LibcameraCamera::take_completion() {
  auto waited = session_->wait(options_.frame_timeout);
  if (!waited) return lost(fmt::format("disconnected ({})", waited.error().message));
  if (!*waited) {
    return make_error(fmt::format("{}: no frame for {:.1f} s", where(), static_cast<double>(options_.frame_timeout) / 1e9));
  }
  const LibcameraCompletion& completion = **waited;
  Taken taken;
  taken.controls_tag = completion.controls_tag;
  taken.metadata = completion.metadata;
  if (completion.outcome == LibcameraCompletion::Outcome::cancelled) return taken;  // the camera is stopping
  Result<cv::Mat> image = make_error("the pipeline marked the frame failed");
  if (completion.outcome == LibcameraCompletion::Outcome::frame) {
    image = to_grey(grey_fourcc_, completion.plane, granted_->size, granted_->stride);
  }
  // The request goes back to the camera before anything else can fail, with the controls
  // waiting to be sent.
  const LibcameraControlValues* controls = queued_controls_ ? &*queued_controls_ : nullptr;
  const Status requeued = session_->queue(completion.request, controls, controls ? controls_tag_ : 0);
  if (!requeued) return lost(fmt::format("queueing a request again failed ({})", requeued.error().message));
  queued_controls_.reset();
  if (!image) {
    taken.problem = fmt::format("{}: frame {}: {}", where(), completion.sequence, image.error().message);
    return taken;
  }
  taken.frame = to_frame(completion, *image);
  return taken;
}

Result<Frame> LibcameraCamera::next_frame() {
  if (!started_) return make_error(fmt::format("camera {}: next_frame before start", options_.name));
  if (!pending_.empty()) {
    Frame frame = std::move(pending_.front());
    pending_.pop_front();
    return frame;
  }
  if (!session_) {
    // Away: wait for the next try, but return now and then so that the capture thread can be
    // stopped.
    const Nanoseconds now = clock_.now();
    if (now < next_attempt_) {
      clock_.sleep_until(std::min(next_attempt_, now + options_.reconnect_wait_slice));
      if (clock_.now() < next_attempt_) return make_error(fmt::format("{}: away, waiting to reopen", where()));
    }
    auto opened = open_and_stream();
    if (!opened || *opened == Opened::absent) {
      close_session();
      const Nanoseconds delay = backoff_.next_delay();
      next_attempt_ = clock_.now() + delay;
      const std::string why = opened ? fmt::format("{}: libcamera has no such camera", where()) : opened.error().message;
      return make_error(fmt::format("{}; next try in {:.1f} s", why, static_cast<double>(delay) / 1e9));
    }
    if (next_sequence_ > 0) {
      ++reconnects_;
      logger().info("{}: back after reconnecting", where());
    }
    backoff_.reset();
  }
  for (;;) {
    auto taken = take_completion();
    if (!taken) return taken.error();
    if (!taken->problem.empty()) return make_error(taken->problem);
    if (taken->frame) return std::move(*taken->frame);
  }
}

Result<CameraControls> LibcameraCamera::set_controls(const CameraControls& controls) {
  if (!session_) {
    controls_ = controls;  // sent with the start
    return controls;
  }
  auto values = libcamera_controls_for(&controls, options_.fps, *camera_, options_.name);
  if (!values) return values.error();  // the camera is left as it was
  controls_ = controls;
  queued_controls_ = *values;
  logged_applied_ = true;  // the read-back below says what was applied
  const uint64_t tag = ++controls_tag_;
  // The frames after the request that carries them show whether they were applied; they
  // are kept for next_frame().
  std::optional<CameraControls> seen;
  bool carried = false;
  for (int i = 0; i < options_.settle_frames; ++i) {
    auto taken = take_completion();
    if (!taken) return make_error(fmt::format("{} (while its controls were set)", taken.error().message));
    carried = carried || taken->controls_tag == tag;
    if (!taken->frame) continue;
    pending_.push_back(std::move(*taken->frame));
    while (pending_.size() > 2) pending_.pop_front();  // the newest are what sensing wants
    if (!carried) continue;
    seen = applied_controls(taken->metadata, controls);
    if (!seen) {
      logger().warn("{}: its metadata does not report the exposure; taking {} as set", where(), describe_controls(controls));
      return controls;
    }
    if (controls_settled(*seen, controls)) break;
  }
  if (!seen) return make_error(fmt::format("{}: no frame in {} carried its new controls", where(), options_.settle_frames));
  if (!controls_settled(*seen, controls)) {
    logger().warn("{}: asked {}, the pipeline applies {} (it clamps to the sensor's range)", where(), describe_controls(controls),
                  describe_controls(*seen));
  } else {
    logger().info("{}: auto modes off, the pipeline applies {} ({} asked)", where(), describe_controls(*seen), describe_controls(controls));
  }
  return *seen;
}

}  // namespace touchshell::hw
