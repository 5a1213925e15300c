#include "touchshell/sense/segmentation.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace touchshell::sense {
namespace {

Status check_frame(const cv::Mat& frame, cv::Size size, const char* what) {
  if (frame.empty() || frame.type() != CV_8UC1) return make_error(fmt::format("{}: need an 8-bit single-channel frame", what));
  if (frame.size() != size) {
    return make_error(fmt::format("{}: frame is {}x{}, the background {}x{}", what, frame.cols, frame.rows, size.width, size.height));
  }
  return {};
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

}  // namespace

Status BackgroundOptions::check() const {
  if (!(sigma_factor > 0) || !(min_threshold_dn > 0 && min_threshold_dn < 255) || !(adapt_rate >= 0 && adapt_rate <= 1)) {
    return make_error("background: options out of range");
  }
  return {};
}

Status BlobOptions::check() const {
  if (min_area_px < 1 || max_area_px < min_area_px) return make_error("blobs: area limits out of range");
  return {};
}

Result<BackgroundModel> BackgroundModel::learn(std::span<const cv::Mat> frames, const BackgroundOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  if (frames.size() < 2) return make_error("background: at least two frames are needed to measure the noise");
  const cv::Size size = frames.front().size();
  cv::Mat sum = cv::Mat::zeros(size, CV_64F), sum2 = cv::Mat::zeros(size, CV_64F);
  for (const cv::Mat& f : frames) {
    if (auto s = check_frame(f, size, "background"); !s) return s.error();
    cv::Mat d;
    f.convertTo(d, CV_64F);
    sum += d;
    sum2 += d.mul(d);
  }
  const double n = static_cast<double>(frames.size());
  BackgroundModel m;
  m.options_ = options;
  cv::Mat mean = sum / n;
  cv::Mat variance = sum2 / n - mean.mul(mean);
  cv::max(variance, 0.0, variance);
  cv::Mat sd;
  cv::sqrt(variance * (n / (n - 1)), sd);
  mean.convertTo(m.mean_, CV_32F);
  sd.convertTo(m.noise_, CV_32F);
  m.update_limit();
  return m;
}

void BackgroundModel::update_limit() {
  cv::Mat threshold = noise_ * options_.sigma_factor;
  cv::max(threshold, options_.min_threshold_dn, threshold);
  cv::Mat limit = mean_ + threshold;
  limit.convertTo(limit_, CV_8U);  // saturates at 255: such a pixel cannot be foreground
}

Status BackgroundModel::adapt(const cv::Mat& frame, const cv::Mat& foreground) {
  if (auto s = check_frame(frame, size(), "background"); !s) return s;
  if (foreground.size() != size() || foreground.type() != CV_8UC1) {
    return make_error("background: the foreground mask must be 8-bit and the frame's size");
  }
  if (options_.adapt_rate <= 0) return {};
  cv::Mat f;
  frame.convertTo(f, CV_32F);
  cv::Mat background_only = foreground == 0;
  cv::accumulateWeighted(f, mean_, options_.adapt_rate, background_only);
  update_limit();
  return {};
}

Result<Segmentation> segment(const cv::Mat& frame, const BackgroundModel& background, const BlobOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  if (auto s = check_frame(frame, background.size(), "segmentation"); !s) return s.error();
  Segmentation out;
  cv::compare(frame, background.limit(), out.foreground, cv::CMP_GT);
  std::vector<cv::Point> bright;
  cv::findNonZero(out.foreground, bright);  // row by row, left to right
  if (bright.empty()) return out;
  // Union-find over the bright pixels only, 8-connected: each pixel links to its left
  // neighbour and to the three above, found in the previous row's run of indices.
  std::vector<int> parent(bright.size());
  std::iota(parent.begin(), parent.end(), 0);
  size_t row_start = 0, previous_start = 0, previous_end = 0;
  for (size_t i = 0; i < bright.size(); ++i) {
    if (i > 0 && bright[i].y != bright[i - 1].y) {
      if (bright[i].y == bright[i - 1].y + 1) {
        previous_start = row_start;
        previous_end = i;
      } else {
        previous_start = previous_end = i;  // a gap of rows: nothing above
      }
      row_start = i;
    }
    const cv::Point p = bright[i];
    if (i > row_start && bright[i - 1].x == p.x - 1) parent[static_cast<size_t>(find_root(parent, static_cast<int>(i)))] = find_root(parent, static_cast<int>(i - 1));
    // The row above, x - 1 .. x + 1: a binary search in its sorted run.
    auto first = std::lower_bound(bright.begin() + static_cast<long>(previous_start), bright.begin() + static_cast<long>(previous_end), p.x - 1,
                                  [](const cv::Point& q, int x) { return q.x < x; });
    for (auto it = first; it != bright.begin() + static_cast<long>(previous_end) && it->x <= p.x + 1; ++it) {
      const int j = static_cast<int>(it - bright.begin());
      parent[static_cast<size_t>(find_root(parent, static_cast<int>(i)))] = find_root(parent, j);
    }
  }
  std::vector<Blob> blobs;
  std::vector<int> root_to_blob(bright.size(), -1);
  for (size_t i = 0; i < bright.size(); ++i) {
    const int r = find_root(parent, static_cast<int>(i));
    int& b = root_to_blob[static_cast<size_t>(r)];
    if (b < 0) {
      b = static_cast<int>(blobs.size());
      blobs.emplace_back();
    }
    Blob& blob = blobs[static_cast<size_t>(b)];
    const cv::Point p = bright[i];
    const float w = static_cast<float>(frame.at<uint8_t>(p)) - background.mean().at<float>(p);
    blob.pixels.push_back(p);
    blob.weights.push_back(w);
  }
  for (Blob& blob : blobs) {
    blob.area_px = static_cast<double>(blob.pixels.size());
    if (blob.area_px < options.min_area_px) {
      ++out.rejected_small;
      continue;
    }
    if (blob.area_px > options.max_area_px) {
      ++out.rejected_large;
      continue;
    }
    double sx = 0, sy = 0;
    for (size_t k = 0; k < blob.pixels.size(); ++k) {
      const double w = blob.weights[k];
      blob.sum_dn += w;
      sx += w * blob.pixels[k].x;
      sy += w * blob.pixels[k].y;
      if (w > blob.peak_dn) {
        blob.peak_dn = w;
        blob.background_at_peak_dn = background.mean().at<float>(blob.pixels[k]);
      }
    }
    blob.centroid = blob.sum_dn > 0 ? Eigen::Vector2d(sx / blob.sum_dn, sy / blob.sum_dn) : Eigen::Vector2d::Zero();
    out.blobs.push_back(std::move(blob));
  }
  std::sort(out.blobs.begin(), out.blobs.end(), [](const Blob& a, const Blob& b) { return a.area_px > b.area_px; });
  return out;
}

}  // namespace touchshell::sense
