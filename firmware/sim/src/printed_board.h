#pragma once
// The printed calibration board the sim jig holds: a checkerboard or a ChArUco board, as paper
// reflects light. The squares are exact (their corners are what calibration measures); a
// ChArUco board's markers come from OpenCV's own drawing of the board, so that they are the
// markers its detector looks for.

#include <opencv2/core.hpp>

#include "touchshell/core/calibration_target.h"

namespace touchshell::sim {

class PrintedBoard {
 public:
  explicit PrintedBoard(const CheckerboardSpec& spec);
  // The print's reflectance (0..1) at a point of the board (mm, in the board frame: inner
  // corner (0, 0) at the origin, x along a row), or a negative value off the sheet.
  float reflectance(float x, float y) const;

 private:
  CheckerboardSpec spec_;
  float x_min_ = 0, x_max_ = 0, y_min_ = 0, y_max_ = 0;  // the sheet, with its white margin
  cv::Mat markers_;             // ChArUco: OpenCV's drawing of the whole board, CV_8U
  float texels_per_mm_ = 0;
};

}  // namespace touchshell::sim
