#pragma once
// The second strategy: Gray-code stripes decoded per camera pixel, then turned into the same
// kind of correspondences as the circles (one per point of a projector grid), so that the
// rest of the scan (triangulation, surface, evaluation) is shared and the two compare on
// equal terms. Pure.

#include <map>
#include <opencv2/core.hpp>
#include <string>

#include "touchshell/calib/circle_decoding.h"
#include "touchshell/calib/patterns.h"

namespace touchshell::calib {

struct GrayCodeOptions {
  double min_contrast_dn = 12;  // white - black, below which a pixel is not lit enough
  double min_bit_ratio = 0.25;  // |plane - inverse| / (white - black) for every bit read
  // The finest stripes drown in the shell's scattering blur (about 4 projector px): the
  // lowest bits are not read, so a pixel is known to a block of 2^ignored_low_bits px.
  int ignored_low_bits = 4;
  int min_votes = 6;            // camera pixels needed for a block
  Status check() const;
};

// The grid of block centres the correspondences are given at: every `blocks_per_step`-th
// block, one shift, for build_surface() and the evaluation.
CirclePatternOptions gray_code_grid(ImageSize projector, const GrayCodeOptions& options, int blocks_per_step = 2);

// Per pixel: the projector block it sees (its top-left pixel), or (-1, -1). CV_32SC2.
Result<cv::Mat> decode_gray_code(ImageSize projector, const std::map<std::string, cv::Mat>& images,
                                 const GrayCodeOptions& options);

// For every point of `grid` (from gray_code_grid), the centroid of the camera pixels that
// decoded to its block: a "circle" found in this camera.
CameraDecoding gray_code_correspondences(const CircleGrid& grid, const cv::Mat& decoded, const GrayCodeOptions& options);

}  // namespace touchshell::calib
