#include "touchshell/hw/v4l2_format.h"

#include <fmt/format.h>
#include <linux/videodev2.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgcodecs.hpp>

namespace touchshell::hw {
namespace {

// Y12P (MIPI-packed 12-bit grey) has a name in Linux 5.x headers on, not in every one.
constexpr uint32_t kY12P = v4l2_fourcc('Y', '1', '2', 'P');

constexpr uint32_t kSupported[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_Y16, V4L2_PIX_FMT_Y12, V4L2_PIX_FMT_Y10, kY12P,
                                   V4L2_PIX_FMT_Y10P, V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_UYVY, V4L2_PIX_FMT_MJPEG};

// Bytes a line of `width` pixels takes unpadded, 0 for compressed formats. The MIPI-packed
// greys (what a CSI receiver writes) put 4 pixels in 5 bytes (10-bit) or 2 in 3 (12-bit).
size_t line_bytes(uint32_t fourcc, int width) {
  const auto w = static_cast<size_t>(width);
  switch (fourcc) {
    case V4L2_PIX_FMT_GREY: return w;
    case V4L2_PIX_FMT_Y10:
    case V4L2_PIX_FMT_Y12:
    case V4L2_PIX_FMT_Y16:
    case V4L2_PIX_FMT_YUYV:
    case V4L2_PIX_FMT_UYVY: return 2 * w;
    case V4L2_PIX_FMT_Y10P: return (w + 3) / 4 * 5;
    case kY12P: return (w + 1) / 2 * 3;
    default: return 0;
  }
}

// The 16-bit greys hold 10, 12 or 16 significant bits, little-endian.
int significant_bits(uint32_t fourcc) {
  switch (fourcc) {
    case V4L2_PIX_FMT_Y10: return 10;
    case V4L2_PIX_FMT_Y12: return 12;
    default: return 16;
  }
}

std::string describe(const std::vector<OfferedFormat>& offered) {
  if (offered.empty()) return "nothing";
  std::string out;
  for (const auto& f : offered) {
    for (const auto& s : f.sizes) {
      if (!out.empty()) out += ", ";
      out += fmt::format("{} {}x{}", fourcc_name(f.fourcc), s.size.width, s.size.height);
      if (s.fps_range && s.fps.size() == 2) {
        out += fmt::format(" at {:g}-{:g} fps", s.fps[0], s.fps[1]);
      } else if (!s.fps.empty()) {
        out += " at";
        for (double r : s.fps) out += fmt::format(" {:g}", r);
        out += " fps";
      }
    }
  }
  return out;
}

}  // namespace

std::string fourcc_name(uint32_t fourcc) {
  std::string name;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((fourcc >> (8 * i)) & 0xff);
    name += (c >= 32 && c < 127) ? c : '?';
  }
  while (!name.empty() && name.back() == ' ') name.pop_back();
  return name;
}

std::span<const uint32_t> supported_pixel_formats() { return kSupported; }

Result<FormatChoice> choose_format(const std::vector<OfferedFormat>& offered, ImageSize wanted, double fps,
                                   const std::string& camera) {
  // Each supported format at the board's size, at its rate nearest to `fps` from above (or its
  // fastest below), best pixel format first.
  std::vector<FormatChoice> candidates;
  for (uint32_t fourcc : kSupported) {
    auto format = std::find_if(offered.begin(), offered.end(), [&](const OfferedFormat& f) { return f.fourcc == fourcc; });
    if (format == offered.end()) continue;
    for (const auto& s : format->sizes) {
      if (s.size.width != wanted.width || s.size.height != wanted.height || s.fps.empty()) continue;
      double rate = 0;
      if (s.fps_range) {
        rate = std::clamp(fps, s.fps.front(), s.fps.back());
      } else {
        double at_least = std::numeric_limits<double>::infinity(), fastest_below = 0;
        for (double r : s.fps) {
          if (r + 1e-6 >= fps) at_least = std::min(at_least, r);
          else fastest_below = std::max(fastest_below, r);
        }
        rate = std::isfinite(at_least) ? at_least : fastest_below;
      }
      candidates.push_back({fourcc, wanted, rate});
      break;
    }
  }
  if (candidates.empty()) {
    return make_error(fmt::format("{}: offers no format this build converts at {}x{} (the board's resolution); it offers {}",
                                  camera, wanted.width, wanted.height, describe(offered)));
  }
  // The board's rate matters more than a saved conversion (a slow camera is latency): the
  // best format that reaches it, else the fastest one (the better format on a tie).
  for (const auto& c : candidates) {
    if (c.fps + 1e-6 >= fps) return c;
  }
  return *std::max_element(candidates.begin(), candidates.end(),
                           [](const FormatChoice& a, const FormatChoice& b) { return a.fps + 1e-6 < b.fps; });
}

Result<cv::Mat> to_grey(uint32_t fourcc, std::span<const uint8_t> data, ImageSize size, uint32_t bytes_per_line) {
  if (size.width <= 0 || size.height <= 0) return make_error("to_grey: empty image size");
  if (fourcc == V4L2_PIX_FMT_MJPEG) {
    if (data.empty()) return make_error("MJPG: an empty buffer");
    // cv::imdecode wants a Mat header; it only reads the bytes.
    const cv::Mat encoded(1, static_cast<int>(data.size()), CV_8UC1, const_cast<uint8_t*>(data.data()));
    cv::Mat grey = cv::imdecode(encoded, cv::IMREAD_GRAYSCALE);
    if (grey.empty()) return make_error(fmt::format("MJPG: a {}-byte buffer that does not decode", data.size()));
    if (grey.cols != size.width || grey.rows != size.height) {
      return make_error(fmt::format("MJPG: decoded {}x{}, expected {}x{}", grey.cols, grey.rows, size.width, size.height));
    }
    return grey;
  }
  const size_t line = line_bytes(fourcc, size.width);
  if (line == 0) return make_error(fmt::format("pixel format {} is not supported", fourcc_name(fourcc)));
  const size_t stride = bytes_per_line != 0 ? bytes_per_line : line;
  if (stride < line) {
    return make_error(fmt::format("{}: a line of {} bytes is shorter than {} pixels", fourcc_name(fourcc), stride, size.width));
  }
  const size_t needed = stride * (size.height - 1) + line;
  if (data.size() < needed) {
    return make_error(fmt::format("{}: a buffer of {} bytes, {}x{} needs {}", fourcc_name(fourcc), data.size(), size.width,
                                  size.height, needed));
  }
  cv::Mat grey(size.height, size.width, CV_8UC1);
  const int shift = significant_bits(fourcc) - 8;
  for (int y = 0; y < size.height; ++y) {
    const uint8_t* in = data.data() + stride * y;
    uint8_t* out = grey.ptr<uint8_t>(y);
    switch (fourcc) {
      case V4L2_PIX_FMT_GREY:
        std::copy(in, in + size.width, out);
        break;
      case V4L2_PIX_FMT_YUYV:  // Y0 U Y1 V
        for (int x = 0; x < size.width; ++x) out[x] = in[2 * x];
        break;
      case V4L2_PIX_FMT_UYVY:  // U Y0 V Y1
        for (int x = 0; x < size.width; ++x) out[x] = in[2 * x + 1];
        break;
      case V4L2_PIX_FMT_Y10P:  // P0 P1 P2 P3 (the high 8 bits each), then their low bits in one byte
        for (int x = 0; x < size.width; ++x) out[x] = in[x / 4 * 5 + x % 4];
        break;
      case kY12P:  // P0 P1 (the high 8 bits each), then their low nibbles in one byte
        for (int x = 0; x < size.width; ++x) out[x] = in[x / 2 * 3 + x % 2];
        break;
      default:  // Y10, Y12, Y16: little-endian 16-bit words
        for (int x = 0; x < size.width; ++x) {
          const unsigned word = in[2 * x] | (static_cast<unsigned>(in[2 * x + 1]) << 8);
          out[x] = static_cast<uint8_t>(std::min(255u, word >> shift));
        }
        break;
    }
  }
  return grey;
}

Nanoseconds capture_time(const BufferTime& buffer, Nanoseconds frame_period, Nanoseconds dequeued_at) {
  if ((buffer.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) != V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) {
    return dequeued_at - frame_period;
  }
  const Nanoseconds stamp = buffer.seconds * kNanosecondsPerSecond + buffer.microseconds * 1000;
  switch (buffer.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) {
    case V4L2_BUF_FLAG_TSTAMP_SRC_SOE: return stamp + frame_period / 2;
    default: return stamp - frame_period / 2;  // V4L2_BUF_FLAG_TSTAMP_SRC_EOF
  }
}

}  // namespace touchshell::hw
