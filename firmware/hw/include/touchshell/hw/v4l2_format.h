#pragma once
// The pure half of V4L2 capture: which of the formats a camera offers to ask for, how to turn
// its buffers into the 8-bit grey frames sensing takes, and when a buffer was captured.
// Tested with constructed inputs; the device half is v4l2_camera.h.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"
#include "touchshell/core/time.h"

namespace touchshell::hw {

// The four characters of a pixel format ("GREY", "YUYV"), for messages.
std::string fourcc_name(uint32_t fourcc);

// The pixel formats this backend converts, best first: grey needs no conversion, the 16-bit
// greys keep the sensor's depth until the shift, the MIPI-packed greys (Y12P, Y10P) are what
// a CSI receiver writes, YUYV and UYVY carry the grey as luma, and
// MJPEG costs a decode per frame (but is all that many USB cameras offer at 60 fps).
std::span<const uint32_t> supported_pixel_formats();

// One frame size a camera offers for a pixel format, with the frame rates it offers there.
struct OfferedSize {
  ImageSize size;
  std::vector<double> fps;  // discrete rates; for a continuous range, its two ends
  bool fps_range = false;   // fps = {min, max}: any rate between them
};
struct OfferedFormat {
  uint32_t fourcc = 0;
  std::vector<OfferedSize> sizes;
};

struct FormatChoice {
  uint32_t fourcc = 0;
  ImageSize size;
  double fps = 0;
};

// The format to ask for: the board's resolution exactly (the calibration was made at it), in
// the best supported pixel format that reaches `fps` there (at its nearest rate not below
// it); when none does, the format with the fastest rate. The error names the camera and
// lists what it offers.
Result<FormatChoice> choose_format(const std::vector<OfferedFormat>& offered, ImageSize wanted, double fps,
                                   const std::string& camera);

// One captured buffer as an 8-bit grey image of `size` (a copy: the buffer goes back to the
// driver). `bytes_per_line` is the driver's stride (0: packed). Errors say what is short or
// unsupported.
Result<cv::Mat> to_grey(uint32_t fourcc, std::span<const uint8_t> data, ImageSize size, uint32_t bytes_per_line);

// When a buffer's frame was captured (mid-exposure, DESIGN.md §2), on the monotonic clock.
struct BufferTime {
  int64_t seconds = 0, microseconds = 0;  // the buffer's timestamp
  uint32_t flags = 0;                     // the buffer's V4L2_BUF_FLAG_* bits
};
// A monotonic timestamp taken at the start of exposure moves forward half a frame, one taken
// at the end of the frame moves back half a frame (the exposure is at most a frame period and
// its length is not reported). A timestamp on another clock is not comparable with ours: the
// time the buffer was dequeued, less a frame, stands in for it.
Nanoseconds capture_time(const BufferTime& buffer, Nanoseconds frame_period, Nanoseconds dequeued_at);

}  // namespace touchshell::hw
