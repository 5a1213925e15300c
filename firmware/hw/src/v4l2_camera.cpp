#include "touchshell/hw/v4l2_camera.h"

#include <fmt/format.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "touchshell/core/log.h"
#include "touchshell/hw/v4l2_enumerate.h"

namespace touchshell::hw {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("v4l2");
  return l;
}

// Errors that mean the device is gone, not that this call went wrong.
bool is_unplug(int error) { return error == ENODEV || error == ENXIO || error == EIO || error == ENOENT; }

std::string errno_text(int error) { return fmt::format("{} ({})", std::strerror(error), error); }

}  // namespace

V4l2Camera::V4l2Camera(V4l2CameraOptions options, std::unique_ptr<V4l2Device> device, Clock& clock)
    : options_(std::move(options)), device_(std::move(device)), clock_(clock), backoff_(options_.backoff), fps_(options_.fps) {}

V4l2Camera::~V4l2Camera() { stop(); }

int V4l2Camera::call(unsigned long request, void* argument) {
  return retry_interrupted([&] { return device_->ioctl(request, argument); }, options_.retry);
}

Result<std::vector<OfferedFormat>> V4l2Camera::enumerate() {
  return enumerate_v4l2_formats([this](unsigned long request, void* argument) { return call(request, argument); }, options_.size,
                                options_.fps);
}

Status V4l2Camera::open_device() {
  if (device_->open(options_.device) != 0) {
    const int error = errno;
    return make_error(fmt::format("camera {} ({}): cannot open: {}", options_.name, options_.device, errno_text(error)));
  }
  open_ = true;
  return {};
}

Status V4l2Camera::open_and_stream() {
  if (auto s = open_device(); !s) return s;
  return stream();
}

Status V4l2Camera::stream() {
  const std::string where = fmt::format("camera {} ({})", options_.name, options_.device);
  v4l2_capability capability{};
  if (call(VIDIOC_QUERYCAP, &capability) != 0) {
    const int error = errno;
    close_device();
    return make_error(fmt::format("{}: not a V4L2 device: {}", where, errno_text(error)));
  }
  const uint32_t caps = (capability.capabilities & V4L2_CAP_DEVICE_CAPS) ? capability.device_caps : capability.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
    close_device();
    return make_error(fmt::format("{}: is not a streaming capture device (a metadata node? try the other /dev/video of this camera)", where));
  }
  auto offered = enumerate();
  if (!offered) {
    close_device();
    return offered.error();
  }
  auto choice = choose_format(*offered, options_.size, options_.fps, where);
  if (!choice) {
    close_device();
    return choice.error();
  }
  v4l2_format format{};
  format.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  format.fmt.pix.width = static_cast<uint32_t>(choice->size.width);
  format.fmt.pix.height = static_cast<uint32_t>(choice->size.height);
  format.fmt.pix.pixelformat = choice->fourcc;
  format.fmt.pix.field = V4L2_FIELD_NONE;
  if (call(VIDIOC_S_FMT, &format) != 0) {
    const int error = errno;
    close_device();
    return make_error(fmt::format("{}: setting {} {}x{} failed: {}", where, fourcc_name(choice->fourcc), choice->size.width,
                                  choice->size.height, errno_text(error)));
  }
  // The driver may adjust what it was asked for; anything but the board's size is an error.
  if (format.fmt.pix.pixelformat != choice->fourcc || static_cast<int>(format.fmt.pix.width) != choice->size.width ||
      static_cast<int>(format.fmt.pix.height) != choice->size.height) {
    close_device();
    return make_error(fmt::format("{}: asked for {} {}x{}, the driver gave {} {}x{}", where, fourcc_name(choice->fourcc),
                                  choice->size.width, choice->size.height, fourcc_name(format.fmt.pix.pixelformat),
                                  format.fmt.pix.width, format.fmt.pix.height));
  }
  bytes_per_line_ = format.fmt.pix.bytesperline;
  v4l2_streamparm parameters{};
  parameters.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  parameters.parm.capture.timeperframe.numerator = 1000;
  parameters.parm.capture.timeperframe.denominator = static_cast<uint32_t>(std::lround(choice->fps * 1000));
  if (call(VIDIOC_S_PARM, &parameters) == 0 && parameters.parm.capture.timeperframe.numerator != 0) {
    fps_ = static_cast<double>(parameters.parm.capture.timeperframe.denominator) / parameters.parm.capture.timeperframe.numerator;
  } else {
    fps_ = choice->fps;  // a driver without S_PARM runs at its one rate
  }
  if (std::abs(fps_ - options_.fps) > 0.5) {
    logger().warn("{}: runs at {:g} fps, the board says {:g}", where, fps_, options_.fps);
  }
  format_ = *choice;
  v4l2_requestbuffers request{};
  request.count = static_cast<uint32_t>(options_.buffers);
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  if (call(VIDIOC_REQBUFS, &request) != 0 || request.count < 2) {
    const int error = errno;
    close_device();
    return make_error(fmt::format("{}: cannot get capture buffers: {}", where,
                                  request.count < 2 ? std::string("fewer than 2") : errno_text(error)));
  }
  for (uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer buffer{};
    buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buffer.memory = V4L2_MEMORY_MMAP;
    buffer.index = i;
    if (call(VIDIOC_QUERYBUF, &buffer) != 0) {
      const int error = errno;
      close_device();
      return make_error(fmt::format("{}: buffer {}: {}", where, i, errno_text(error)));
    }
    void* address = device_->mmap(buffer.length, buffer.m.offset);
    if (address == nullptr) {
      const int error = errno;
      close_device();
      return make_error(fmt::format("{}: mapping buffer {}: {}", where, i, errno_text(error)));
    }
    buffers_.push_back({address, buffer.length});
    if (call(VIDIOC_QBUF, &buffer) != 0) {
      const int error = errno;
      close_device();
      return make_error(fmt::format("{}: queueing buffer {}: {}", where, i, errno_text(error)));
    }
  }
  if (controls_) {
    if (auto applied = apply_controls(); !applied) {
      close_device();
      return applied.error();
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (call(VIDIOC_STREAMON, &type) != 0) {
    const int error = errno;
    close_device();
    return make_error(fmt::format("{}: cannot start streaming: {}", where, errno_text(error)));
  }
  streaming_ = true;
  first_of_stream_ = true;
  logger().info("{}: {} {}x{} at {:g} fps, {} buffers", where, fourcc_name(format_.fourcc), format_.size.width,
                format_.size.height, fps_, buffers_.size());
  return {};
}

Result<CameraControls> V4l2Camera::set_controls(const CameraControls& controls) {
  const std::optional<CameraControls> before = controls_;
  controls_ = controls;
  if (!open_) return controls;  // set when it opens
  auto applied = apply_controls();
  if (!applied) controls_ = before;  // the camera was left as it was
  return applied;
}

Result<CameraControls> V4l2Camera::apply_controls() {
  const std::string where = fmt::format("camera {} ({})", options_.name, options_.device);
  const auto has = [&](uint32_t id) {
    v4l2_queryctrl query{};
    query.id = id;
    return call(VIDIOC_QUERYCTRL, &query) == 0 && !(query.flags & V4L2_CTRL_FLAG_DISABLED);
  };
  std::vector<v4l2_ext_control> set;
  const auto add = [&](uint32_t id, int32_t value) {
    v4l2_ext_control c{};
    c.id = id;
    c.value = value;
    set.push_back(c);
  };
  // The auto modes first: a driver refuses a manual exposure while auto exposure is on.
  if (has(V4L2_CID_EXPOSURE_AUTO)) add(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL);
  if (has(V4L2_CID_AUTOGAIN)) add(V4L2_CID_AUTOGAIN, 0);
  if (has(V4L2_CID_AUTO_WHITE_BALANCE)) add(V4L2_CID_AUTO_WHITE_BALANCE, 0);
  if (!has(V4L2_CID_EXPOSURE_ABSOLUTE)) {
    return make_error(fmt::format("{}: has no exposure control (V4L2_CID_EXPOSURE_ABSOLUTE), so its exposure cannot be fixed; "
                                  "'v4l2-ctl -d {} --list-ctrls' lists what it has",
                                  where, options_.device));
  }
  const uint32_t exposure_id = V4L2_CID_EXPOSURE_ABSOLUTE;
  add(exposure_id, static_cast<int32_t>(std::lround(controls_->exposure_us / 100.0)));
  uint32_t gain_id = 0;
  if (controls_->gain) {
    gain_id = has(V4L2_CID_ANALOGUE_GAIN) ? V4L2_CID_ANALOGUE_GAIN : has(V4L2_CID_GAIN) ? V4L2_CID_GAIN : 0;
    if (gain_id == 0) {
      return make_error(fmt::format("{}: has no gain control (V4L2_CID_ANALOGUE_GAIN or V4L2_CID_GAIN); remove 'gain' from its "
                                    "controls in the board",
                                    where));
    }
    add(gain_id, static_cast<int32_t>(std::lround(*controls_->gain)));
  }
  v4l2_ext_controls request{};
  request.which = V4L2_CTRL_WHICH_CUR_VAL;
  request.count = static_cast<uint32_t>(set.size());
  request.controls = set.data();
  if (call(VIDIOC_S_EXT_CTRLS, &request) != 0) {
    const int error = errno;
    const uint32_t at = request.error_idx < set.size() ? set[request.error_idx].id : 0;
    return make_error(fmt::format("{}: setting its controls failed at control 0x{:x}: {}", where, at, errno_text(error)));
  }
  // What the driver really set: it clamps and rounds to its own steps.
  std::vector<v4l2_ext_control> read(1);
  read[0].id = exposure_id;
  if (gain_id != 0) {
    read.emplace_back();
    read.back().id = gain_id;
  }
  v4l2_ext_controls back{};
  back.which = V4L2_CTRL_WHICH_CUR_VAL;
  back.count = static_cast<uint32_t>(read.size());
  back.controls = read.data();
  if (call(VIDIOC_G_EXT_CTRLS, &back) != 0) {
    return make_error(fmt::format("{}: reading its controls back failed: {}", where, errno_text(errno)));
  }
  CameraControls applied;
  const int32_t exposure = read[0].value;  // copies: the fields are packed
  applied.exposure_us = exposure * 100.0;
  if (gain_id != 0) {
    const int32_t gain = read[1].value;
    applied.gain = gain;
  }
  logger().info("{}: auto modes off, exposure {:g} us (asked {:g}), gain {}", where, applied.exposure_us, controls_->exposure_us,
                applied.gain ? fmt::format("{:g} (asked {:g})", *applied.gain, *controls_->gain) : std::string("as it was"));
  return applied;
}

void V4l2Camera::close_device() {
  if (streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    call(VIDIOC_STREAMOFF, &type);  // fails on an unplugged camera, which is fine
    streaming_ = false;
  }
  for (const auto& b : buffers_) device_->munmap(b.address, b.length);
  buffers_.clear();
  if (open_) {
    device_->close();
    open_ = false;
  }
}

Status V4l2Camera::start() {
  if (started_) return {};
  next_sequence_ = 0;
  last_timestamp_ = 0;
  backoff_.reset();
  if (auto opened = open_device(); !opened) {
    // Not plugged in (yet): it starts unplugged, and next_frame() reopens it when it comes.
    next_attempt_ = clock_.now() + backoff_.next_delay();
    logger().warn("{}; waiting for it", opened.error().message);
  } else if (auto s = stream(); !s) {
    return s;  // it is there but not usable: the board or the camera is wrong
  }
  started_ = true;
  return {};
}

void V4l2Camera::stop() {
  close_device();
  started_ = false;
}

Error V4l2Camera::lost(const std::string& what, int error) {
  close_device();
  const Nanoseconds delay = backoff_.next_delay();
  next_attempt_ = clock_.now() + delay;
  logger().warn("camera {} ({}): {}: {}; reopening in {:.1f} s", options_.name, options_.device, what, errno_text(error),
                static_cast<double>(delay) / 1e9);
  return make_error(fmt::format("camera {} ({}): {}: {}", options_.name, options_.device, what, errno_text(error)));
}

Result<Frame> V4l2Camera::next_frame() {
  if (!started_) return make_error(fmt::format("camera {}: next_frame before start", options_.name));
  const Nanoseconds period = period_of(fps_);
  if (!streaming_) {
    // Unplugged: wait for the next try, but return now and then so that the capture thread
    // can be stopped.
    const Nanoseconds now = clock_.now();
    if (now < next_attempt_) {
      clock_.sleep_until(std::min(next_attempt_, now + options_.reconnect_wait_slice));
      if (clock_.now() < next_attempt_) return make_error(fmt::format("camera {} ({}): unplugged, waiting to reopen", options_.name, options_.device));
    }
    if (auto s = open_and_stream(); !s) {
      const Nanoseconds delay = backoff_.next_delay();
      next_attempt_ = clock_.now() + delay;
      return make_error(fmt::format("{}; next try in {:.1f} s", s.error().message, static_cast<double>(delay) / 1e9));
    }
    ++reconnects_;
    backoff_.reset();
    logger().info("camera {} ({}): back after reconnecting", options_.name, options_.device);
  }
  const int timeout_ms = static_cast<int>(options_.frame_timeout / 1'000'000);
  const int ready = retry_interrupted([&] { return device_->wait_readable(timeout_ms); }, options_.retry);
  if (ready < 0) {
    const int error = errno;
    if (is_unplug(error)) return lost("gone while waiting for a frame", error);
    return make_error(fmt::format("camera {}: waiting for a frame: {}", options_.name, errno_text(error)));
  }
  if (ready == 0) {
    return make_error(fmt::format("camera {} ({}): no frame for {:.1f} s", options_.name, options_.device,
                                  static_cast<double>(options_.frame_timeout) / 1e9));
  }
  v4l2_buffer buffer{};
  buffer.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buffer.memory = V4L2_MEMORY_MMAP;
  if (call(VIDIOC_DQBUF, &buffer) != 0) {
    const int error = errno;
    if (is_unplug(error)) return lost("unplugged", error);
    return make_error(fmt::format("camera {}: dequeueing a frame: {}", options_.name, errno_text(error)));
  }
  const Nanoseconds dequeued_at = clock_.now();
  Result<cv::Mat> image = make_error("no buffer");
  if (buffer.index >= buffers_.size()) {
    image = make_error(fmt::format("the driver returned buffer {} of {}", buffer.index, buffers_.size()));
  } else if (buffer.flags & V4L2_BUF_FLAG_ERROR) {
    image = make_error("the driver marked the frame corrupt");
  } else {
    const auto* bytes = static_cast<const uint8_t*>(buffers_[buffer.index].address);
    image = to_grey(format_.fourcc, {bytes, std::min<size_t>(buffer.bytesused, buffers_[buffer.index].length)},
                    format_.size, bytes_per_line_);
  }
  const uint32_t driver_sequence = buffer.sequence;
  const BufferTime when{static_cast<int64_t>(buffer.timestamp.tv_sec), static_cast<int64_t>(buffer.timestamp.tv_usec), buffer.flags};
  // The buffer goes back to the driver before anything else can fail.
  if (call(VIDIOC_QBUF, &buffer) != 0) {
    const int error = errno;
    if (is_unplug(error)) return lost("unplugged", error);
    return make_error(fmt::format("camera {}: requeueing a buffer: {}", options_.name, errno_text(error)));
  }
  if (!image) return make_error(fmt::format("camera {}: {}", options_.name, image.error().message));
  Frame frame;
  frame.timestamp = capture_time(when, period, dequeued_at);
  if (first_of_stream_) {
    // A new stream (the start, or a reconnect): the driver's sequence restarts. The frames
    // missed meanwhile are counted from the time that passed.
    first_of_stream_ = false;
    stream_first_sequence_ = driver_sequence;
    uint64_t missed = 0;
    if (next_sequence_ > 0 && frame.timestamp > last_timestamp_) {
      missed = static_cast<uint64_t>(std::max<long long>(0, std::llround(static_cast<double>(frame.timestamp - last_timestamp_) / period) - 1));
    }
    stream_sequence_base_ = next_sequence_ + missed;
  }
  frame.sequence = stream_sequence_base_ + (driver_sequence - stream_first_sequence_);
  next_sequence_ = frame.sequence + 1;
  last_timestamp_ = frame.timestamp;
  frame.image = std::move(*image);
  return frame;
}

}  // namespace touchshell::hw
