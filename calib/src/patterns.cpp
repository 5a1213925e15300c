#include "touchshell/calib/patterns.h"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>

namespace touchshell::calib {

Status CirclePatternOptions::check() const {
  if (projector.width <= 0 || projector.height <= 0) return make_error("circle patterns: projector size must be positive");
  if (!(radius_px >= 1)) return make_error("circle patterns: radius_px must be at least 1");
  if (!(pitch_px >= 2 * radius_px + 2)) {
    return make_error(fmt::format("circle patterns: pitch_px {} leaves no gap between circles of radius {}", pitch_px, radius_px));
  }
  if (shifts.empty()) return make_error("circle patterns: at least one shift");
  for (const auto& s : shifts) {
    if (s.x < 0 || s.x >= 1 || s.y < 0 || s.y >= 1) return make_error("circle patterns: shifts are in [0, 1) pitches");
  }
  return {};
}

CircleGrid::CircleGrid(const CirclePatternOptions& options) : options_(options) {
  const double p = options.pitch_px, r = options.radius_px;
  // Room for a whole circle at every shift, with a radius of margin.
  columns_ = static_cast<int>(std::floor((options.projector.width - 2 * r - p) / p)) + 1;
  rows_ = static_cast<int>(std::floor((options.projector.height - 2 * r - p) / p)) + 1;
  const double x0 = options.origin_px ? options.origin_px->x : (options.projector.width - 1 - (columns_ - 1 + 0.5) * p) / 2;
  const double y0 = options.origin_px ? options.origin_px->y : (options.projector.height - 1 - (rows_ - 1 + 0.5) * p) / 2;
  const int total = columns_ * rows_;
  bits_ = bits_for(total);
  for (size_t s = 0; s < options.shifts.size(); ++s) {
    for (int j = 0; j < rows_; ++j) {
      for (int i = 0; i < columns_; ++i) {
        const int id = static_cast<int>(s) * total + j * columns_ + i;
        circles_.push_back({id, static_cast<int>(s), j, i,
                            {x0 + (i + options.shifts[s].x) * p, y0 + (j + options.shifts[s].y) * p}});
      }
    }
  }
}

const Circle* CircleGrid::circle(int id) const {
  return id >= 0 && id < static_cast<int>(circles_.size()) ? &circles_[static_cast<size_t>(id)] : nullptr;
}

cv::Mat CircleGrid::draw(int shift, const std::function<bool(const Circle&)>& lit) const {
  cv::Mat image(options_.projector.height, options_.projector.width, CV_8UC1, cv::Scalar(0));
  // Sub-pixel centres with 4 fractional bits, anti-aliased edges.
  constexpr int kShift = 4;
  const double scale = 1 << kShift;
  for (const Circle& c : circles_) {
    if (c.shift != shift || !lit(c)) continue;
    cv::circle(image, cv::Point(static_cast<int>(std::lround(c.centre.x * scale)), static_cast<int>(std::lround(c.centre.y * scale))),
               static_cast<int>(std::lround(options_.radius_px * scale)), cv::Scalar(255), cv::FILLED, cv::LINE_AA, kShift);
  }
  return image;
}

std::vector<Pattern> CircleGrid::patterns() const {
  std::vector<Pattern> out;
  out.push_back({PatternKind::black, 0, 0, false, "black",
                 cv::Mat(options_.projector.height, options_.projector.width, CV_8UC1, cv::Scalar(0))});
  const int per_shift = circles_per_shift();
  for (int s = 0; s < static_cast<int>(options_.shifts.size()); ++s) {
    out.push_back({PatternKind::full, s, 0, false, fmt::format("shift{}_full", s), draw(s, [](const Circle&) { return true; })});
    for (int b = 0; b < bits_; ++b) {
      auto bit_of = [b, per_shift](const Circle& c) { return (((c.id % per_shift) >> b) & 1) != 0; };
      out.push_back({PatternKind::bit, s, b, false, fmt::format("shift{}_bit{}", s, b), draw(s, bit_of)});
      out.push_back({PatternKind::inverse_bit, s, b, false, fmt::format("shift{}_bit{}_inverse", s, b),
                     draw(s, [&](const Circle& c) { return !bit_of(c); })});
    }
  }
  return out;
}

int bits_for(int count) {
  int bits = 1;
  while ((1 << bits) < count) ++bits;
  return bits;
}

std::vector<Pattern> gray_code_patterns(ImageSize projector) {
  std::vector<Pattern> out;
  out.push_back({PatternKind::black, 0, 0, false, "black", cv::Mat(projector.height, projector.width, CV_8UC1, cv::Scalar(0))});
  out.push_back({PatternKind::full, 0, 0, false, "white", cv::Mat(projector.height, projector.width, CV_8UC1, cv::Scalar(255))});
  for (bool vertical : {false, true}) {
    const int bits = bits_for(vertical ? projector.height : projector.width);
    for (int b = bits - 1; b >= 0; --b) {
      cv::Mat plane(projector.height, projector.width, CV_8UC1);
      for (int y = 0; y < projector.height; ++y) {
        for (int x = 0; x < projector.width; ++x) {
          const int value = vertical ? y : x;
          const int gray = value ^ (value >> 1);
          plane.at<uint8_t>(y, x) = ((gray >> b) & 1) != 0 ? 255 : 0;
        }
      }
      const std::string axis = vertical ? "v" : "u";
      out.push_back({PatternKind::gray_code, 0, b, vertical, fmt::format("gray_{}{}", axis, b), plane});
      cv::Mat inverse;
      cv::bitwise_not(plane, inverse);
      out.push_back({PatternKind::inverse_gray_code, 0, b, vertical, fmt::format("gray_{}{}_inverse", axis, b), inverse});
    }
  }
  return out;
}

}  // namespace touchshell::calib
