#pragma once
// Per camera: the background model and the segmentation of IR frames into blobs. Pure
// functions and a small value type; no threads, no I/O.
//
// Touches are sparse: one pass comparing each frame against a precomputed 8-bit limit image
// finds the bright pixels (64 at a time, through OpenCV's universal intrinsics), and only
// those pixels are labelled and measured.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "touchshell/core/result.h"

namespace touchshell::sense {

struct BackgroundOptions {
  // A pixel is foreground when brighter than the background's mean by
  // max(min_threshold_dn, sigma_factor * its noise).
  double sigma_factor = 6;
  double min_threshold_dn = 10;
  // Where no touch is, adapt() blends each new frame in at this rate: slow IR drift (the
  // illuminators warming up, daylight) does not pile up into false touches.
  double adapt_rate = 0.02;
  Status check() const;
};

// The IR background of one camera: per-pixel mean and noise, learnt from frames with no
// touch, and the 8-bit limit image that segmentation compares against.
class BackgroundModel {
 public:
  // At least two frames, 8-bit single channel, all the same size.
  static Result<BackgroundModel> learn(std::span<const cv::Mat> frames, const BackgroundOptions& options);

  const cv::Mat& mean() const { return mean_; }        // CV_32F, digital numbers
  const cv::Mat& noise() const { return noise_; }      // CV_32F, standard deviation
  const cv::Mat& limit() const { return limit_; }      // CV_8U: foreground above this
  cv::Size size() const { return mean_.size(); }

  // Blends `frame` in where `foreground` (CV_8U, same size) is zero.
  Status adapt(const cv::Mat& frame, const cv::Mat& foreground);

 private:
  BackgroundOptions options_;
  cv::Mat mean_, noise_, limit_;
  cv::Mat threshold_;  // CV_32F: max(min_threshold_dn, sigma_factor * noise), fixed once learnt
};

struct BlobOptions {
  int min_area_px = 4;
  int max_area_px = 4000;  // a palm pressed flat is larger: it is not a touch
  // Fingers close together give glows that run into one another above the threshold. A
  // connected blob is split at the saddles between its peaks (a watershed over its pixels),
  // unless a peak rises less than this above its saddle: by split_prominence times its
  // height, and by split_prominence_dn. Noise on one glow's top never splits it.
  double split_prominence = 0.15;
  double split_prominence_dn = 8;
  Status check() const;
};

struct Blob {
  std::vector<cv::Point> pixels;     // every foreground pixel of the blob
  std::vector<float> weights;        // per pixel: brightness above the background
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // weighted, CAM2
  double area_px = 0;
  double peak_dn = 0;                // the brightest pixel above the background
  double background_at_peak_dn = 0;  // the background's mean under that pixel
  double sum_dn = 0;                 // summed brightness above the background
};

struct Segmentation {
  std::vector<Blob> blobs;     // within the area limits, largest first
  int rejected_small = 0, rejected_large = 0;
};

// The frame must match the background's size and be 8-bit single channel.
Result<Segmentation> segment(const cv::Mat& frame, const BackgroundModel& background, const BlobOptions& options);
// CV_8U, 255 at every pixel of `frame` brighter than the background's limit: every blob's
// pixels, those outside the area limits too. The frame must be as segment() asks.
cv::Mat foreground_mask(const cv::Mat& frame, const BackgroundModel& background);

}  // namespace touchshell::sense
