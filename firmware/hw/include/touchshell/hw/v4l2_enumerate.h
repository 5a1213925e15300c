#pragma once
// What a V4L2 capture node offers, asked through its ioctls: every pixel format with its
// frame sizes and rates (ENUM_FMT, ENUM_FRAMESIZES, ENUM_FRAMEINTERVALS), and its controls
// (QUERYCTRL). V4l2Camera negotiates from the formats; `touchshell cameras list` prints both.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/hw/v4l2_format.h"

namespace touchshell::hw {

// An ioctl with the kernel's conventions: -1 and errno on failure (V4l2Device::ioctl, with
// its retries).
using V4l2Call = std::function<int(unsigned long request, void* argument)>;

// The formats a node offers. A stepwise size range yields `board_size` when the range holds
// it; without a board size (a listing), its two ends. A size without listed rates gets
// `default_fps` (a driver that lists none streams at the one rate it has).
std::vector<OfferedFormat> enumerate_v4l2_formats(const V4l2Call& call, std::optional<ImageSize> board_size, double default_fps);

struct V4l2ControlInfo {
  std::string name;  // as the driver names it ("Exposure Time, Absolute")
  uint32_t id = 0;
  int64_t minimum = 0, maximum = 0, step = 0, default_value = 0;
};

// Every enabled control the node has, in the driver's order.
std::vector<V4l2ControlInfo> enumerate_v4l2_controls(const V4l2Call& call);

}  // namespace touchshell::hw
