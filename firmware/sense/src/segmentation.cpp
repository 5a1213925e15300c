#include "touchshell/sense/segmentation.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <numeric>
#include <opencv2/core/hal/intrin.hpp>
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

// Pixels tested at a time by the scan for bright pixels: one bit each in a 64-bit word.
constexpr int kScanBlock = 64;

// Bit i set where frame pixel f[i] is brighter than its limit l[i], for the n <= kScanBlock
// pixels at f; the bits from n up are clear. A whole block is four 16-byte compares through
// OpenCV's universal intrinsics (SSE2 here, NEON on arm64 boards).
uint64_t bright_bits(const uint8_t* f, const uint8_t* l, int n) {
  uint64_t bits = 0;
#if CV_SIMD128
  static_assert(kScanBlock == 64);
  if (n == kScanBlock) {
    for (int k = 0; k < 4; ++k) {
      const auto lanes = static_cast<uint16_t>(cv::v_signmask(cv::v_load(f + 16 * k) > cv::v_load(l + 16 * k)));
      bits |= uint64_t{lanes} << (16 * k);
    }
    return bits;
  }
#endif
  for (int i = 0; i < n; ++i) bits |= uint64_t{f[i] > l[i]} << i;
  return bits;
}

// One row of the background's adaptation, in one pass: where `guard` is 0 the mean becomes
// (1 - rate) * mean + rate * frame, as cv::accumulateWeighted does, and the limit is the
// mean plus the threshold, rounded and saturated as convertTo does. OpenCV's own calls took
// five passes over the frame's floats (about 1 ms a VGA camera here, on the frame set that
// adapts).
void blend_row(const uint8_t* frame, const uint8_t* guard, float* mean, const float* threshold, uint8_t* limit, int w, float rate) {
  int x = 0;
#if CV_SIMD128
  const cv::v_float32x4 gain = cv::v_setall_f32(rate), keep = cv::v_setall_f32(1 - rate);
  const cv::v_uint32x4 zero = cv::v_setzero_u32();
  for (; x + 16 <= w; x += 16) {
    cv::v_uint16x8 f16[2], g16[2];
    cv::v_expand(cv::v_load(frame + x), f16[0], f16[1]);
    cv::v_expand(cv::v_load(guard + x), g16[0], g16[1]);
    cv::v_int32x4 rounded[4];
    for (int k = 0; k < 4; ++k) {
      cv::v_uint32x4 f32[2], g32[2];
      cv::v_expand(f16[k / 2], f32[0], f32[1]);
      cv::v_expand(g16[k / 2], g32[0], g32[1]);
      const cv::v_float32x4 old = cv::v_load(mean + x + 4 * k);
      const cv::v_float32x4 blended = old * keep + cv::v_cvt_f32(cv::v_reinterpret_as_s32(f32[k % 2])) * gain;
      const cv::v_float32x4 kept = cv::v_select(cv::v_reinterpret_as_f32(g32[k % 2] == zero), blended, old);
      cv::v_store(mean + x + 4 * k, kept);
      rounded[k] = cv::v_round(kept + cv::v_load(threshold + x + 4 * k));
    }
    cv::v_store(limit + x, cv::v_pack_u(cv::v_pack(rounded[0], rounded[1]), cv::v_pack(rounded[2], rounded[3])));
  }
#endif
  for (; x < w; ++x) {
    if (guard[x] == 0) mean[x] = mean[x] * (1 - rate) + static_cast<float>(frame[x]) * rate;
    limit[x] = cv::saturate_cast<uint8_t>(mean[x] + threshold[x]);
  }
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
  if (!(split_prominence >= 0) || !(split_prominence_dn >= 0)) return make_error("blobs: split prominence must be at least 0");
  return {};
}

namespace {

// The blob's pixels flooded from the brightest down: a pixel next to one region joins it; a
// pixel next to two is their saddle, where the region with the lower peak merges into the
// other unless its peak stands out by the prominence. Returns a region per pixel, from 0.
std::vector<int> watershed(const Blob& blob, const BlobOptions& options, int& regions) {
  const size_t n = blob.pixels.size();
  int x0 = blob.pixels[0].x, y0 = blob.pixels[0].y, x1 = x0, y1 = y0;
  for (const cv::Point& p : blob.pixels) x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  const int w = x1 - x0 + 3, h = y1 - y0 + 3;  // a border of one: neighbours need no bounds test
  std::vector<int> at(static_cast<size_t>(w) * static_cast<size_t>(h), -1);
  for (size_t k = 0; k < n; ++k) at[static_cast<size_t>((blob.pixels[k].y - y0 + 1) * w + (blob.pixels[k].x - x0 + 1))] = static_cast<int>(k);
  // Brightest first, by whole DN (weights are frame minus background, under 256): a
  // counting sort, as the blob's pixels are many and their levels few.
  constexpr int kLevels = 256;
  std::vector<int> bucket(n), first(kLevels + 1, 0);
  for (size_t k = 0; k < n; ++k) {
    bucket[k] = kLevels - 1 - std::clamp(static_cast<int>(blob.weights[k]), 0, kLevels - 1);
    ++first[static_cast<size_t>(bucket[k]) + 1];
  }
  for (int b = 0; b < kLevels; ++b) first[static_cast<size_t>(b) + 1] += first[static_cast<size_t>(b)];
  std::vector<int> order(n);
  for (size_t k = 0; k < n; ++k) order[static_cast<size_t>(first[static_cast<size_t>(bucket[k])]++)] = static_cast<int>(k);
  std::vector<int> label(n, -1), parent;
  std::vector<float> peak;
  auto root = [&](int r) {
    while (parent[static_cast<size_t>(r)] != r) r = parent[static_cast<size_t>(r)] = parent[static_cast<size_t>(parent[static_cast<size_t>(r)])];
    return r;
  };
  for (int k : order) {
    const cv::Point p = blob.pixels[static_cast<size_t>(k)];
    const float wk = blob.weights[static_cast<size_t>(k)];
    int best = -1;
    int seen[8], count = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int j = at[static_cast<size_t>((p.y - y0 + 1 + dy) * w + (p.x - x0 + 1 + dx))];
        if (j < 0 || label[static_cast<size_t>(j)] < 0) continue;
        const int r = root(label[static_cast<size_t>(j)]);
        if (std::find(seen, seen + count, r) == seen + count) seen[count++] = r;
        if (best < 0 || peak[static_cast<size_t>(r)] > peak[static_cast<size_t>(best)]) best = r;
      }
    }
    if (best < 0) {
      label[static_cast<size_t>(k)] = static_cast<int>(peak.size());
      parent.push_back(static_cast<int>(peak.size()));
      peak.push_back(wk);
      continue;
    }
    for (int i = 0; i < count; ++i) {
      const int r = seen[i];
      if (r == best) continue;
      const float rise = peak[static_cast<size_t>(r)] - wk;  // the lower peak above this saddle
      if (rise < std::max(static_cast<float>(options.split_prominence_dn), static_cast<float>(options.split_prominence) * peak[static_cast<size_t>(r)])) {
        parent[static_cast<size_t>(r)] = best;  // a bump on the same glow
      }
    }
    label[static_cast<size_t>(k)] = best;
  }
  std::vector<int> number(peak.size(), -1);
  regions = 0;
  for (size_t k = 0; k < n; ++k) {
    const int r = root(label[k]);
    if (number[static_cast<size_t>(r)] < 0) number[static_cast<size_t>(r)] = regions++;
    label[k] = number[static_cast<size_t>(r)];
  }
  return label;
}

// Whether only one of the bins is at least as bright as each of its neighbours, by whole DN
// as the watershed orders them. The flood starts a region only at a bin whose neighbours
// all come after it, none brighter: with one such bin it makes one region, and most
// fingertips' glows are one smooth hill. `index` maps the bins' w x h box to the bins.
bool single_top(const Blob& bins, const std::vector<int>& index, int x0, int y0, int w, int h) {
  const auto level = [&](size_t i) { return std::clamp(static_cast<int>(bins.weights[i]), 0, 255); };
  int tops = 0;
  for (size_t i = 0; i < bins.pixels.size(); ++i) {
    const int bx = bins.pixels[i].x - x0, by = bins.pixels[i].y - y0, own = level(i);
    bool top = true;
    for (int dy = -1; dy <= 1 && top; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = bx + dx, y = by + dy;
        if (x < 0 || y < 0 || x >= w || y >= h) continue;
        const int j = index[static_cast<size_t>(y * w + x)];
        if (j >= 0 && level(static_cast<size_t>(j)) > own) {
          top = false;
          break;
        }
      }
    }
    if (top && ++tops > 1) return false;
  }
  return true;
}

// The watershed on 2 x 2 bins of the blob (each the brightest of its pixels), then each pixel
// takes its bin's region: a fingertip's glow is tens of pixels across, so the bins lose no
// saddle, and the flood costs a quarter.
std::vector<int> split_regions(const Blob& blob, const BlobOptions& options, int& regions) {
  int x0 = blob.pixels[0].x >> 1, y0 = blob.pixels[0].y >> 1, x1 = x0, y1 = y0;
  for (const cv::Point& p : blob.pixels) x0 = std::min(x0, p.x >> 1), y0 = std::min(y0, p.y >> 1), x1 = std::max(x1, p.x >> 1), y1 = std::max(y1, p.y >> 1);
  const int w = x1 - x0 + 1;
  std::vector<int> index(static_cast<size_t>(w) * static_cast<size_t>(y1 - y0 + 1), -1);
  Blob bins;
  std::vector<int> bin_of(blob.pixels.size());
  for (size_t k = 0; k < blob.pixels.size(); ++k) {
    const cv::Point b(blob.pixels[k].x >> 1, blob.pixels[k].y >> 1);
    int& i = index[static_cast<size_t>((b.y - y0) * w + (b.x - x0))];
    if (i < 0) {
      i = static_cast<int>(bins.pixels.size());
      bins.pixels.push_back(b);
      bins.weights.push_back(blob.weights[k]);
    } else {
      bins.weights[static_cast<size_t>(i)] = std::max(bins.weights[static_cast<size_t>(i)], blob.weights[k]);
    }
    bin_of[k] = i;
  }
  if (bins.pixels.size() < 2 || single_top(bins, index, x0, y0, w, y1 - y0 + 1)) {
    regions = 1;
    return std::vector<int>(blob.pixels.size(), 0);
  }
  const std::vector<int> bin_region = watershed(bins, options, regions);
  std::vector<int> region(blob.pixels.size());
  for (size_t k = 0; k < region.size(); ++k) region[k] = bin_region[static_cast<size_t>(bin_of[k])];
  return region;
}

// The blob's totals, centroid and peak from its pixels and weights.
void measure(Blob& blob, const BackgroundModel& background) {
  blob.area_px = static_cast<double>(blob.pixels.size());
  blob.sum_dn = 0;
  blob.peak_dn = 0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < blob.pixels.size(); ++k) {
    const double w = blob.weights[k];
    blob.sum_dn += w;
    c += w * Eigen::Vector2d(blob.pixels[k].x, blob.pixels[k].y);
    if (w > blob.peak_dn) {
      blob.peak_dn = w;
      blob.background_at_peak_dn = background.mean().at<float>(blob.pixels[k]);
    }
  }
  blob.centroid = blob.sum_dn > 0 ? Eigen::Vector2d(c / blob.sum_dn) : Eigen::Vector2d::Zero();
}

}  // namespace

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
  m.threshold_ = m.noise_ * options.sigma_factor;
  cv::max(m.threshold_, options.min_threshold_dn, m.threshold_);
  cv::Mat limit = m.mean_ + m.threshold_;
  limit.convertTo(m.limit_, CV_8U);  // saturates at 255: such a pixel cannot be foreground
  return m;
}

Status BackgroundModel::adapt(const cv::Mat& frame, const cv::Mat& foreground) {
  if (auto s = check_frame(frame, size(), "background"); !s) return s;
  if (foreground.size() != size() || foreground.type() != CV_8UC1) {
    return make_error("background: the foreground mask must be 8-bit and the frame's size");
  }
  if (options_.adapt_rate <= 0) return {};
  for (int y = 0; y < frame.rows; ++y) {
    blend_row(frame.ptr<uint8_t>(y), foreground.ptr<uint8_t>(y), mean_.ptr<float>(y), threshold_.ptr<float>(y), limit_.ptr<uint8_t>(y),
              frame.cols, static_cast<float>(options_.adapt_rate));
  }
  return {};
}

cv::Mat foreground_mask(const cv::Mat& frame, const BackgroundModel& background) {
  cv::Mat mask;
  cv::compare(frame, background.limit(), mask, cv::CMP_GT);
  return mask;
}

Result<Segmentation> segment(const cv::Mat& frame, const BackgroundModel& background, const BlobOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  if (auto s = check_frame(frame, background.size(), "segmentation"); !s) return s.error();
  Segmentation out;
  // Runs of bright pixels, row by row, straight from the frame and the limit: a frame is
  // almost all dark, so the cost of an empty frame is this scan, and sixty-four pixels are
  // tested at a time (no mask is written; foreground_mask() makes one when one is needed).
  struct Run {
    int y, x0, x1;  // [x0, x1)
  };
  std::vector<Run> runs;
  std::vector<size_t> row_first(static_cast<size_t>(frame.rows) + 1);
  const cv::Mat& limit = background.limit();
  for (int y = 0; y < frame.rows; ++y) {
    row_first[static_cast<size_t>(y)] = runs.size();
    const uint8_t* f = frame.ptr<uint8_t>(y);
    const uint8_t* l = limit.ptr<uint8_t>(y);
    const float* mean = background.mean().ptr<float>(y);
    const int w = frame.cols;
    int open = -1;  // where the run being read began, in an earlier block or this one
    // The background's mean under each run is read when the blob is gathered, after the
    // whole frame: asked for now, it is in the cache by then.
    const auto close_run = [&](int end) {
      runs.push_back({y, open, end});
      for (int p = open; p < end; p += 16) __builtin_prefetch(mean + p);
      open = -1;
    };
    for (int x = 0; x < w; x += kScanBlock) {
      const int n = std::min(kScanBlock, w - x);
      const uint64_t bits = bright_bits(f + x, l + x, n);
      for (int i = 0; i < n;) {
        if (open < 0) {
          if ((bits >> i) == 0) break;
          i += std::countr_zero(bits >> i);
          open = x + i;
        }
        const uint64_t dark = ~bits >> i;  // ones past n: a run ends by the block's end
        if (dark == 0) break;              // bright to the end of a whole block: it runs on
        i += std::countr_zero(dark);
        close_run(x + i);
      }
    }
    if (open >= 0) close_run(w);
  }
  row_first[static_cast<size_t>(frame.rows)] = runs.size();
  if (runs.empty()) return out;
  // Union-find over runs, 8-connected: a run joins every run of the row above that
  // overlaps it or touches it diagonally.
  std::vector<int> parent(runs.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (int y = 1; y < frame.rows; ++y) {
    size_t a = row_first[static_cast<size_t>(y - 1)];
    const size_t a_end = row_first[static_cast<size_t>(y)];
    for (size_t b = row_first[static_cast<size_t>(y)]; b < row_first[static_cast<size_t>(y) + 1]; ++b) {
      while (a < a_end && runs[a].x1 < runs[b].x0) ++a;  // ends left of b's diagonal reach
      for (size_t k = a; k < a_end && runs[k].x0 <= runs[b].x1; ++k) {
        parent[static_cast<size_t>(find_root(parent, static_cast<int>(b)))] = find_root(parent, static_cast<int>(k));
      }
    }
  }
  // Areas first, so that blobs outside the limits are never gathered pixel by pixel.
  std::vector<int> area(runs.size(), 0);
  for (size_t i = 0; i < runs.size(); ++i) area[static_cast<size_t>(find_root(parent, static_cast<int>(i)))] += runs[i].x1 - runs[i].x0;
  std::vector<int> root_to_blob(runs.size(), -1);
  std::vector<Blob> blobs;
  for (size_t i = 0; i < runs.size(); ++i) {
    if (parent[i] != static_cast<int>(i)) continue;
    if (area[i] < options.min_area_px) {
      ++out.rejected_small;
    } else if (area[i] > options.max_area_px) {
      ++out.rejected_large;
    } else {
      root_to_blob[i] = static_cast<int>(blobs.size());
      blobs.emplace_back();
      blobs.back().pixels.reserve(static_cast<size_t>(area[i]));
      blobs.back().weights.reserve(static_cast<size_t>(area[i]));
      blobs.back().area_px = area[i];
    }
  }
  for (size_t i = 0; i < runs.size(); ++i) {
    const int b = root_to_blob[static_cast<size_t>(find_root(parent, static_cast<int>(i)))];
    if (b < 0) continue;
    Blob& blob = blobs[static_cast<size_t>(b)];
    const Run& r = runs[i];
    const uint8_t* f = frame.ptr<uint8_t>(r.y);
    const float* mean = background.mean().ptr<float>(r.y);
    for (int x = r.x0; x < r.x1; ++x) {
      const float w = static_cast<float>(f[x]) - mean[x];
      blob.pixels.emplace_back(x, r.y);
      blob.weights.push_back(w);
    }
  }
  std::vector<Blob> split;
  for (Blob& blob : blobs) {
    int regions = 1;
    const std::vector<int> region = blob.pixels.size() > 1 ? split_regions(blob, options, regions) : std::vector<int>(blob.pixels.size(), 0);
    if (regions == 1) {
      measure(blob, background);
      split.push_back(std::move(blob));
      continue;
    }
    std::vector<Blob> parts(static_cast<size_t>(regions));
    for (size_t k = 0; k < blob.pixels.size(); ++k) {
      parts[static_cast<size_t>(region[k])].pixels.push_back(blob.pixels[k]);
      parts[static_cast<size_t>(region[k])].weights.push_back(blob.weights[k]);
    }
    for (Blob& part : parts) {
      if (static_cast<int>(part.pixels.size()) < options.min_area_px) {
        ++out.rejected_small;
        continue;
      }
      measure(part, background);
      split.push_back(std::move(part));
    }
  }
  blobs = std::move(split);
  out.blobs = std::move(blobs);
  std::sort(out.blobs.begin(), out.blobs.end(), [](const Blob& a, const Blob& b) { return a.area_px > b.area_px; });
  return out;
}

}  // namespace touchshell::sense
