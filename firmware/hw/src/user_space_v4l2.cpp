#include "touchshell/hw/user_space_v4l2.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace touchshell::hw {
namespace {

// Buffer offsets for mmap, as a driver hands them out: one page-aligned slot per buffer.
constexpr int64_t kSlot = int64_t{1} << 24;

int fail(int error) {
  errno = error;
  return -1;
}

uint32_t rate_of(const CameraSource& source) { return static_cast<uint32_t>(std::lround(source.fps())); }

}  // namespace

int UserSpaceV4l2Device::open(const std::string&) {
  open_ = true;
  return 0;
}

void UserSpaceV4l2Device::close() {
  if (streaming_) source_.stop();
  streaming_ = false;
  open_ = false;
  buffers_.clear();
  queued_.clear();
}

void* UserSpaceV4l2Device::mmap(size_t length, int64_t offset) {
  const auto index = static_cast<size_t>(offset / kSlot);
  if (offset % kSlot != 0 || index >= buffers_.size() || length != buffers_[index].size()) {
    errno = EINVAL;
    return nullptr;
  }
  return buffers_[index].data();
}

int UserSpaceV4l2Device::wait_readable(int) {
  if (!streaming_) return fail(EINVAL);
  return queued_.empty() ? 0 : 1;
}

int UserSpaceV4l2Device::ioctl(unsigned long request, void* argument) {
  if (!open_) return fail(EBADF);
  const ImageSize size = source_.size();
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(argument);
      std::memset(cap, 0, sizeof(*cap));
      std::snprintf(reinterpret_cast<char*>(cap->driver), sizeof(cap->driver), "%s", "touchshell");
      std::snprintf(reinterpret_cast<char*>(cap->card), sizeof(cap->card), "%s", source_.name().c_str());
      cap->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS;
      cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
      return 0;
    }
    case VIDIOC_ENUM_FMT: {
      auto* desc = static_cast<v4l2_fmtdesc*>(argument);
      if (desc->index > 0) return fail(EINVAL);
      desc->pixelformat = V4L2_PIX_FMT_GREY;
      return 0;
    }
    case VIDIOC_ENUM_FRAMESIZES: {
      auto* frame_size = static_cast<v4l2_frmsizeenum*>(argument);
      if (frame_size->index > 0 || frame_size->pixel_format != V4L2_PIX_FMT_GREY) return fail(EINVAL);
      frame_size->type = V4L2_FRMSIZE_TYPE_DISCRETE;
      frame_size->discrete.width = static_cast<uint32_t>(size.width);
      frame_size->discrete.height = static_cast<uint32_t>(size.height);
      return 0;
    }
    case VIDIOC_ENUM_FRAMEINTERVALS: {
      auto* interval = static_cast<v4l2_frmivalenum*>(argument);
      if (interval->index > 0 || interval->pixel_format != V4L2_PIX_FMT_GREY) return fail(EINVAL);
      interval->type = V4L2_FRMIVAL_TYPE_DISCRETE;
      interval->discrete = {1, rate_of(source_)};
      return 0;
    }
    case VIDIOC_S_FMT: {
      auto* f = static_cast<v4l2_format*>(argument);
      if (streaming_) return fail(EBUSY);
      // One format and size: the driver answers with what it has, as drivers adjust.
      f->fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
      f->fmt.pix.width = static_cast<uint32_t>(size.width);
      f->fmt.pix.height = static_cast<uint32_t>(size.height);
      f->fmt.pix.field = V4L2_FIELD_NONE;
      bytes_per_line_ = static_cast<uint32_t>(size.width) + kRowPadding;
      f->fmt.pix.bytesperline = bytes_per_line_;
      f->fmt.pix.sizeimage = bytes_per_line_ * static_cast<uint32_t>(size.height);
      return 0;
    }
    case VIDIOC_S_PARM: {
      auto* p = static_cast<v4l2_streamparm*>(argument);
      p->parm.capture.timeperframe = {1, rate_of(source_)};
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(argument);
      if (r->memory != V4L2_MEMORY_MMAP) return fail(EINVAL);
      if (bytes_per_line_ == 0) return fail(EINVAL);  // S_FMT first
      buffers_.assign(r->count, std::vector<uint8_t>(static_cast<size_t>(bytes_per_line_) * static_cast<size_t>(size.height)));
      queued_.clear();
      return 0;
    }
    case VIDIOC_QUERYBUF: {
      auto* b = static_cast<v4l2_buffer*>(argument);
      if (b->index >= buffers_.size()) return fail(EINVAL);
      b->length = static_cast<uint32_t>(buffers_[b->index].size());
      b->m.offset = static_cast<uint32_t>(b->index * kSlot);
      return 0;
    }
    case VIDIOC_QBUF: {
      const uint32_t index = static_cast<v4l2_buffer*>(argument)->index;
      if (index >= buffers_.size()) return fail(EINVAL);
      queued_.push_back(index);
      return 0;
    }
    case VIDIOC_STREAMON: {
      if (streaming_) return 0;
      if (auto s = source_.start(); !s) return fail(EIO);
      streaming_ = true;
      source_sequence_ = 0;
      return 0;
    }
    case VIDIOC_STREAMOFF:
      if (streaming_) source_.stop();
      streaming_ = false;
      return 0;
    case VIDIOC_DQBUF:
      return dequeue(argument);
    case VIDIOC_QUERYCTRL:
      return query_control(argument);
    case VIDIOC_S_EXT_CTRLS:
    case VIDIOC_G_EXT_CTRLS:
      return controls(request, argument);
    default:
      return fail(ENOTTY);
  }
}

namespace {

// The controls this device has, in id order as drivers walk them, each as a UVC camera
// describes it (every step is 1).
struct ControlDescription {
  uint32_t id;
  const char* name;
  v4l2_ctrl_type type;
  int32_t minimum, maximum, default_value;
};
constexpr ControlDescription kControls[] = {
    {V4L2_CID_AUTOGAIN, "Gain, Automatic", V4L2_CTRL_TYPE_BOOLEAN, 0, 1, 1},
    // On auto, as cameras ship.
    {V4L2_CID_EXPOSURE_AUTO, "Auto Exposure", V4L2_CTRL_TYPE_MENU, V4L2_EXPOSURE_AUTO, V4L2_EXPOSURE_APERTURE_PRIORITY,
     V4L2_EXPOSURE_APERTURE_PRIORITY},
    {V4L2_CID_EXPOSURE_ABSOLUTE, "Exposure Time, Absolute", V4L2_CTRL_TYPE_INTEGER, 1, 10000 /* 1 s */, 80},
    {V4L2_CID_ANALOGUE_GAIN, "Analogue Gain", V4L2_CTRL_TYPE_INTEGER, 100, 6400, 100},
};

}  // namespace

int UserSpaceV4l2Device::query_control(void* argument) const {
  auto* q = static_cast<v4l2_queryctrl*>(argument);
  const uint32_t id = q->id;
  const ControlDescription* control = nullptr;
  if (id & V4L2_CTRL_FLAG_NEXT_CTRL) {
    // The control after the one given.
    const uint32_t after = id & ~(V4L2_CTRL_FLAG_NEXT_CTRL | V4L2_CTRL_FLAG_NEXT_COMPOUND);
    control = std::find_if(std::begin(kControls), std::end(kControls), [&](const ControlDescription& c) { return c.id > after; });
  } else {
    control = std::find_if(std::begin(kControls), std::end(kControls), [&](const ControlDescription& c) { return c.id == id; });
  }
  if (control == std::end(kControls)) return fail(EINVAL);
  std::memset(q, 0, sizeof(*q));
  q->id = control->id;
  std::snprintf(reinterpret_cast<char*>(q->name), sizeof(q->name), "%s", control->name);
  q->type = control->type;
  q->minimum = control->minimum;
  q->maximum = control->maximum;
  q->step = 1;
  q->default_value = control->default_value;
  return 0;
}

int UserSpaceV4l2Device::controls(unsigned long request, void* argument) {
  auto* list = static_cast<v4l2_ext_controls*>(argument);
  if (list->count > 0 && list->controls == nullptr) return fail(EFAULT);
  const bool set = request == VIDIOC_S_EXT_CTRLS;
  for (uint32_t i = 0; i < list->count; ++i) {
    v4l2_ext_control& c = list->controls[i];
    int32_t* value = c.id == V4L2_CID_EXPOSURE_AUTO      ? &exposure_auto_
                     : c.id == V4L2_CID_AUTOGAIN         ? &autogain_
                     : c.id == V4L2_CID_EXPOSURE_ABSOLUTE ? &exposure_100us_
                     : c.id == V4L2_CID_ANALOGUE_GAIN    ? &gain_hundredths_
                                                         : nullptr;
    if (value == nullptr) {
      list->error_idx = i;
      return fail(EINVAL);
    }
    if (!set) {
      c.value = *value;
      continue;
    }
    // A driver clamps to its ranges; a manual exposure while on auto is refused.
    if (c.id == V4L2_CID_EXPOSURE_ABSOLUTE && exposure_auto_ != V4L2_EXPOSURE_MANUAL) {
      list->error_idx = i;
      return fail(EBUSY);
    }
    const int32_t asked = c.value;  // a copy: the field is packed
    *value = c.id == V4L2_CID_EXPOSURE_ABSOLUTE ? std::clamp(asked, 1, 10000)
             : c.id == V4L2_CID_ANALOGUE_GAIN   ? std::clamp(asked, 100, 6400)
                                                : asked;
  }
  if (set) {
    CameraControls controls;
    controls.exposure_us = exposure_100us_ * 100.0;
    controls.gain = gain_hundredths_ / 100.0;
    if (auto applied = source_.set_controls(controls); !applied) return fail(EIO);
  }
  return 0;
}

int UserSpaceV4l2Device::dequeue(void* argument) {
  if (!streaming_) return fail(EINVAL);
  if (queued_.empty()) return fail(EAGAIN);
  auto frame = source_.next_frame();
  if (!frame) return fail(EIO);  // the source's own error (a sim camera that stopped)
  const ImageSize size = source_.size();
  if (frame->image.type() != CV_8UC1 || frame->image.cols != size.width || frame->image.rows != size.height) return fail(EIO);
  auto* b = static_cast<v4l2_buffer*>(argument);
  b->index = queued_.front();
  queued_.pop_front();
  std::vector<uint8_t>& bytes = buffers_[b->index];
  for (int y = 0; y < size.height; ++y) {
    std::memcpy(bytes.data() + static_cast<size_t>(y) * bytes_per_line_, frame->image.ptr<uint8_t>(y), static_cast<size_t>(size.width));
  }
  // The driver's sequence jumps where the source dropped frames, as a sensor's does.
  if (frame->sequence > source_sequence_) sequence_ += static_cast<uint32_t>(frame->sequence - source_sequence_);
  source_sequence_ = frame->sequence + 1;
  b->sequence = sequence_++;
  b->bytesused = static_cast<uint32_t>(bytes.size());
  b->field = V4L2_FIELD_NONE;
  b->flags = V4L2_BUF_FLAG_MAPPED | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
  // The end of the frame: half a period after the source's mid-exposure time.
  const Nanoseconds end = frame->timestamp + period_of(rate_of(source_)) / 2;
  b->timestamp.tv_sec = end / kNanosecondsPerSecond;
  b->timestamp.tv_usec = (end % kNanosecondsPerSecond) / 1000;
  return 0;
}

}  // namespace touchshell::hw
