#include "touchshell/calib/circle_decoding.h"

#include <fmt/format.h>

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "captures.h"

namespace touchshell::calib {
namespace {

Result<cv::Mat> image_of(const std::map<std::string, cv::Mat>& images, const std::string& name) {
  return capture_as_float(images, name, "circle decoding");
}

}  // namespace

Status CircleDecodingOptions::check() const {
  if (!(min_contrast_dn > 0) || !(local_window_px >= 3) || min_area_px < 1 || max_area_px < min_area_px ||
      !(min_bit_ratio > 0 && min_bit_ratio < 1)) {
    return make_error("circle decoding: options out of range");
  }
  return {};
}

Result<CameraDecoding> decode_circles(const CircleGrid& grid, const std::map<std::string, cv::Mat>& images,
                                      const CircleDecodingOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  auto black = image_of(images, "black");
  if (!black) return black.error();
  CameraDecoding out;
  std::map<int, std::vector<DecodedCircle>> by_id;
  const int per_shift = grid.circles_per_shift();
  for (int s = 0; s < static_cast<int>(grid.options().shifts.size()); ++s) {
    auto full = image_of(images, fmt::format("shift{}_full", s));
    if (!full) return full.error();
    const cv::Mat lit = *full - *black;
    // Circles: brighter than black by a margin, and brighter than their neighbourhood (the
    // shell's scattered light lifts the gaps between circles too).
    cv::Mat local;
    const int window = static_cast<int>(options.local_window_px) | 1;
    cv::blur(lit, local, cv::Size(window, window));
    cv::Mat mask = (lit > options.min_contrast_dn) & (lit > local + options.local_margin_dn);
    cv::Mat labels, stats, centroids;
    const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
    std::vector<cv::Mat> planes, inverses;
    for (int b = 0; b < grid.bits(); ++b) {
      auto plane = image_of(images, fmt::format("shift{}_bit{}", s, b));
      auto inverse = image_of(images, fmt::format("shift{}_bit{}_inverse", s, b));
      if (!plane) return plane.error();
      if (!inverse) return inverse.error();
      planes.push_back(*plane - *inverse);
    }
    // Per blob: weighted centroid and the sums for every bit.
    struct Sums {
      double w = 0, wx = 0, wy = 0;
      std::vector<double> bits;
    };
    std::vector<Sums> sums(static_cast<size_t>(n));
    for (auto& sum : sums) sum.bits.assign(static_cast<size_t>(grid.bits()), 0.0);
    for (int y = 0; y < labels.rows; ++y) {
      const int* row = labels.ptr<int>(y);
      const float* weight = lit.ptr<float>(y);
      for (int x = 0; x < labels.cols; ++x) {
        if (row[x] == 0) continue;
        Sums& sum = sums[static_cast<size_t>(row[x])];
        const double w = weight[x];
        sum.w += w;
        sum.wx += w * x;
        sum.wy += w * y;
        for (int b = 0; b < grid.bits(); ++b) sum.bits[static_cast<size_t>(b)] += planes[static_cast<size_t>(b)].at<float>(y, x);
      }
    }
    for (int label = 1; label < n; ++label) {
      const int area = stats.at<int>(label, cv::CC_STAT_AREA);
      if (area < options.min_area_px || area > options.max_area_px) continue;
      const Sums& sum = sums[static_cast<size_t>(label)];
      if (!(sum.w > 0)) continue;
      ++out.blobs;
      int code = 0;
      double weakest = 1e9;
      for (int b = 0; b < grid.bits(); ++b) {
        const double ratio = sum.bits[static_cast<size_t>(b)] / sum.w;
        weakest = std::min(weakest, std::abs(ratio));
        if (ratio > 0) code |= 1 << b;
      }
      if (weakest < options.min_bit_ratio) {
        ++out.ambiguous;
        continue;
      }
      if (code >= per_shift) {
        ++out.invalid;
        continue;
      }
      const int id = s * per_shift + code;
      by_id[id].push_back({id, {sum.wx / sum.w, sum.wy / sum.w}, static_cast<double>(area), weakest});
    }
  }
  for (auto& [id, found] : by_id) {
    if (found.size() == 1) {
      out.circles.push_back(found.front());
    } else {
      out.invalid += static_cast<int>(found.size());  // the same ID twice: at least one is wrong
    }
  }
  return out;
}

}  // namespace touchshell::calib
