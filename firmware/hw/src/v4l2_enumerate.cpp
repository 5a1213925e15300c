#include "touchshell/hw/v4l2_enumerate.h"

#include <linux/videodev2.h>

#include <cstring>

namespace touchshell::hw {
namespace {

// The rates a node offers at one size.
OfferedSize rates_at(const V4l2Call& call, uint32_t fourcc, ImageSize size, double default_fps) {
  OfferedSize entry{size, {}, false};
  for (uint32_t index = 0;; ++index) {
    v4l2_frmivalenum interval{};
    interval.index = index;
    interval.pixel_format = fourcc;
    interval.width = static_cast<uint32_t>(size.width);
    interval.height = static_cast<uint32_t>(size.height);
    if (call(VIDIOC_ENUM_FRAMEINTERVALS, &interval) != 0) break;  // EINVAL ends the list
    if (interval.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      if (interval.discrete.numerator != 0) {
        entry.fps.push_back(static_cast<double>(interval.discrete.denominator) / interval.discrete.numerator);
      }
    } else {
      // Continuous or stepwise: the fastest rate is the shortest interval.
      const auto& s = interval.stepwise;
      if (s.min.numerator != 0 && s.max.numerator != 0) {
        entry.fps = {static_cast<double>(s.max.denominator) / s.max.numerator, static_cast<double>(s.min.denominator) / s.min.numerator};
        entry.fps_range = true;
      }
      break;
    }
  }
  if (entry.fps.empty()) entry.fps.push_back(default_fps);
  return entry;
}

}  // namespace

std::vector<OfferedFormat> enumerate_v4l2_formats(const V4l2Call& call, std::optional<ImageSize> board_size, double default_fps) {
  std::vector<OfferedFormat> offered;
  for (uint32_t index = 0;; ++index) {
    v4l2_fmtdesc desc{};
    desc.index = index;
    desc.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    if (call(VIDIOC_ENUM_FMT, &desc) != 0) break;  // EINVAL ends the list
    OfferedFormat format{desc.pixelformat, {}};
    for (uint32_t size_index = 0;; ++size_index) {
      v4l2_frmsizeenum size{};
      size.index = size_index;
      size.pixel_format = desc.pixelformat;
      if (call(VIDIOC_ENUM_FRAMESIZES, &size) != 0) break;
      std::vector<ImageSize> sizes;
      if (size.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
        sizes.push_back({static_cast<int>(size.discrete.width), static_cast<int>(size.discrete.height)});
      } else if (board_size) {
        // A stepwise range: only the board's size matters, if the range holds it.
        const auto& s = size.stepwise;
        const auto w = static_cast<uint32_t>(board_size->width), h = static_cast<uint32_t>(board_size->height);
        const bool fits = w >= s.min_width && w <= s.max_width && h >= s.min_height && h <= s.max_height &&
                          (s.step_width == 0 || (w - s.min_width) % s.step_width == 0) &&
                          (s.step_height == 0 || (h - s.min_height) % s.step_height == 0);
        if (fits) sizes.push_back(*board_size);
      } else {
        const auto& s = size.stepwise;
        sizes.push_back({static_cast<int>(s.min_width), static_cast<int>(s.min_height)});
        sizes.push_back({static_cast<int>(s.max_width), static_cast<int>(s.max_height)});
      }
      for (const ImageSize& image_size : sizes) format.sizes.push_back(rates_at(call, desc.pixelformat, image_size, default_fps));
      if (size.type != V4L2_FRMSIZE_TYPE_DISCRETE) break;
    }
    offered.push_back(std::move(format));
  }
  return offered;
}

std::vector<V4l2ControlInfo> enumerate_v4l2_controls(const V4l2Call& call) {
  std::vector<V4l2ControlInfo> controls;
  v4l2_queryctrl query{};
  query.id = V4L2_CTRL_FLAG_NEXT_CTRL;
  while (call(VIDIOC_QUERYCTRL, &query) == 0) {
    if (!(query.flags & V4L2_CTRL_FLAG_DISABLED) && query.type != V4L2_CTRL_TYPE_CTRL_CLASS) {
      V4l2ControlInfo c;
      c.name = std::string(reinterpret_cast<const char*>(query.name), strnlen(reinterpret_cast<const char*>(query.name), sizeof query.name));
      c.id = query.id;
      c.minimum = query.minimum;
      c.maximum = query.maximum;
      c.step = query.step;
      c.default_value = query.default_value;
      controls.push_back(std::move(c));
    }
    query.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
  }
  return controls;
}

}  // namespace touchshell::hw
