#pragma once
// Decoding the circle patterns in one camera's captures: find the circles in the full
// pattern, read each circle's bits against the inverse planes, and give each reliable circle
// its ID. Pure.

#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "touchshell/calib/patterns.h"
#include "touchshell/core/result.h"

namespace touchshell::calib {

struct CircleDecodingOptions {
  double min_contrast_dn = 12;   // a circle pixel is this much brighter than black, at least
  double local_window_px = 15;   // the neighbourhood its brightness is compared with
  double local_margin_dn = 4;    // ... and must exceed by this much
  int min_area_px = 3, max_area_px = 600;
  // |plane - inverse| / (full - black) summed over the circle, below which a bit is
  // ambiguous and the circle is rejected. Direct light gives about 1; scattered light adds
  // the same to both readings and cancels. Below about a half, the blob mixes light from
  // more than the circle (a circle cut by an edge of the shell, a neighbour bleeding in), and
  // its centroid is biased: on the Igea shell one such view, at 0.41, gave a point 5 mm off.
  double min_bit_ratio = 0.5;
  Status check() const;
};

struct DecodedCircle {
  int id = 0;
  cv::Point2d pixel;  // CAM2, intensity-weighted centroid
  double area_px = 0;
  double min_bit_ratio = 0;  // the weakest bit's ratio: a confidence
};

struct CameraDecoding {
  std::vector<DecodedCircle> circles;  // reliable only, sorted by ID
  int blobs = 0;                       // circles found in the full patterns
  int ambiguous = 0;                   // rejected: a bit too close to call
  int invalid = 0;                     // rejected: an ID no circle has, or found twice
};

// `images` maps pattern names (CircleGrid::patterns()) to this camera's capture of them.
Result<CameraDecoding> decode_circles(const CircleGrid& grid, const std::map<std::string, cv::Mat>& images,
                                      const CircleDecodingOptions& options);

}  // namespace touchshell::calib
