#include "touchshell/calib/gray_code.h"

#include <fmt/format.h>

#include <cmath>

#include "captures.h"

namespace touchshell::calib {
namespace {

Result<cv::Mat> as_float(const std::map<std::string, cv::Mat>& images, const std::string& name) {
  return capture_as_float(images, name, "gray code");
}

}  // namespace

Status GrayCodeOptions::check() const {
  if (!(min_contrast_dn > 0) || !(min_bit_ratio > 0 && min_bit_ratio < 1) || ignored_low_bits < 0 ||
      ignored_low_bits > 8 || min_votes < 1) {
    return make_error("gray code: options out of range");
  }
  return {};
}

Result<cv::Mat> decode_gray_code(ImageSize projector, const std::map<std::string, cv::Mat>& images,
                                 const GrayCodeOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  auto black = as_float(images, "black");
  auto white = as_float(images, "white");
  if (!black) return black.error();
  if (!white) return white.error();
  const cv::Mat range = *white - *black;
  cv::Mat code(range.size(), CV_32SC2, cv::Scalar(0, 0));
  cv::Mat valid = range > options.min_contrast_dn;
  for (int axis = 0; axis < 2; ++axis) {
    const std::string name = axis == 0 ? "u" : "v";
    const int bits = bits_for(axis == 0 ? projector.width : projector.height);
    for (int b = bits - 1; b >= options.ignored_low_bits; --b) {
      auto plane = as_float(images, fmt::format("gray_{}{}", name, b));
      auto inverse = as_float(images, fmt::format("gray_{}{}_inverse", name, b));
      if (!plane) return plane.error();
      if (!inverse) return inverse.error();
      const cv::Mat diff = *plane - *inverse;
      for (int y = 0; y < diff.rows; ++y) {
        const float* d = diff.ptr<float>(y);
        const float* r = range.ptr<float>(y);
        uint8_t* ok = valid.ptr<uint8_t>(y);
        cv::Vec2i* c = code.ptr<cv::Vec2i>(y);
        for (int x = 0; x < diff.cols; ++x) {
          if (!ok[x]) continue;
          if (std::abs(d[x]) < options.min_bit_ratio * r[x]) {
            ok[x] = 0;  // ambiguous: a stripe edge, or mostly scattered light
            continue;
          }
          if (d[x] > 0) c[x][axis] |= 1 << b;
        }
      }
    }
  }
  cv::Mat out(range.size(), CV_32SC2, cv::Scalar(-1, -1));
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      if (!valid.at<uint8_t>(y, x)) continue;
      cv::Vec2i g = code.at<cv::Vec2i>(y, x);
      for (int axis = 0; axis < 2; ++axis) {
        int value = g[axis];
        for (int shift = 1; shift < 16; shift <<= 1) value ^= value >> shift;  // Gray -> binary
        // The unread low bits are 0 in the Gray code; in binary they follow the parity of
        // the bits above, so clear them: the block's first pixel.
        g[axis] = value & ~((1 << options.ignored_low_bits) - 1);
      }
      if (g[0] < projector.width && g[1] < projector.height) out.at<cv::Vec2i>(y, x) = g;
    }
  }
  return out;
}

CirclePatternOptions gray_code_grid(ImageSize projector, const GrayCodeOptions& options, int blocks_per_step) {
  const double block = 1 << options.ignored_low_bits;
  CirclePatternOptions grid;
  grid.projector = projector;
  grid.pitch_px = block * blocks_per_step;
  grid.radius_px = 1;
  grid.shifts = {{0, 0}};
  grid.origin_px = cv::Point2d((block - 1) / 2, (block - 1) / 2);  // the first block's centre
  return grid;
}

CameraDecoding gray_code_correspondences(const CircleGrid& grid, const cv::Mat& decoded, const GrayCodeOptions& options) {
  struct Sum {
    double x = 0, y = 0;
    int n = 0;
  };
  std::map<int, Sum> sums;
  const double pitch = grid.options().pitch_px;
  const double block = 1 << options.ignored_low_bits;
  const int blocks_per_step = static_cast<int>(std::lround(pitch / block));
  for (int y = 0; y < decoded.rows; ++y) {
    for (int x = 0; x < decoded.cols; ++x) {
      const cv::Vec2i uv = decoded.at<cv::Vec2i>(y, x);
      if (uv[0] < 0) continue;
      const int bu = uv[0] >> options.ignored_low_bits, bv = uv[1] >> options.ignored_low_bits;
      if (bu % blocks_per_step != 0 || bv % blocks_per_step != 0) continue;  // not a grid block
      const int column = bu / blocks_per_step, row = bv / blocks_per_step;
      if (column >= grid.columns() || row >= grid.rows()) continue;
      const Circle& c = grid.circles()[static_cast<size_t>(row * grid.columns() + column)];
      Sum& s = sums[c.id];
      s.x += x;
      s.y += y;
      ++s.n;
    }
  }
  CameraDecoding out;
  for (const auto& [id, s] : sums) {
    ++out.blobs;
    if (s.n < options.min_votes) continue;
    out.circles.push_back({id, {s.x / s.n, s.y / s.n}, static_cast<double>(s.n), 1.0});
  }
  return out;
}

}  // namespace touchshell::calib
