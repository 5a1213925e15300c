#pragma once
// Structured-light patterns in PRO2 (DESIGN.md §1): binary-coded white circles on black, and
// Gray-code stripes as a second strategy. Pure: options in, images out.
//
// Circles. A grid of circles, pitch `pitch_px`, radius `radius_px`, repeated at `shifts`
// sub-pitch offsets (phase shifts: more correspondences without smaller circles). Every
// circle of a shift has an ID (row-major); its bits are shown as bit planes, each with its
// inverse: a bit is read by comparing a circle's brightness in the plane and its inverse,
// which cancels the shell's scattered (global) light, and a bit whose two readings are too
// close is rejected instead of being read as another ID.
//
// For the default 1920x1080 projector, pitch 30 px and radius 8 px give 64 x 36 = 2,304
// circles per shift, as many as the published system, and 12 bits. Two shifts (0 and half a
// pitch diagonally) double that to 4,608 circles for 1 black + 2 x (1 full + 24 planes) = 51
// images; the published system used 40 images for 2,304 circles.

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"

namespace touchshell::calib {

struct CirclePatternOptions {
  ImageSize projector{1920, 1080};
  double pitch_px = 30;
  double radius_px = 8;
  // Offsets of each shifted grid, in pitches; the first should be (0, 0).
  std::vector<cv::Point2d> shifts = {{0, 0}, {0.5, 0.5}};
  // Where the first circle is; empty: the grid is centred on the projector.
  std::optional<cv::Point2d> origin_px;
  Status check() const;
};

struct Circle {
  int id = 0;     // unique over all shifts: shift * circles_per_shift + row * columns + column
  int shift = 0;
  int row = 0, column = 0;
  cv::Point2d centre;  // PRO2
};

enum class PatternKind { black, full, bit, inverse_bit, gray_code, inverse_gray_code };

struct Pattern {
  PatternKind kind = PatternKind::black;
  int shift = 0;  // circles: which grid
  int bit = 0;    // bit planes: which bit, 0 = least significant
  bool vertical = false;  // Gray code: stripes across u (false) or v (true)
  std::string name;       // for files and progress
  cv::Mat image;          // CV_8UC1, projector size
};

class CircleGrid {
 public:
  explicit CircleGrid(const CirclePatternOptions& options);
  const CirclePatternOptions& options() const { return options_; }
  int columns() const { return columns_; }
  int rows() const { return rows_; }
  int circles_per_shift() const { return columns_ * rows_; }
  int bits() const { return bits_; }
  const std::vector<Circle>& circles() const { return circles_; }
  const Circle* circle(int id) const;

  // black, then for each shift: full, then bit b and its inverse for every bit.
  std::vector<Pattern> patterns() const;

 private:
  cv::Mat draw(int shift, const std::function<bool(const Circle&)>& lit) const;
  CirclePatternOptions options_;
  int columns_ = 0, rows_ = 0, bits_ = 0;
  std::vector<Circle> circles_;
};

// Bits needed to number `count` things (at least 1).
int bits_for(int count);

// Gray-code stripes with their inverses, for per-pixel decoding: ceil(log2(width)) planes
// across u and ceil(log2(height)) across v, plus black and white references.
std::vector<Pattern> gray_code_patterns(ImageSize projector);

}  // namespace touchshell::calib
