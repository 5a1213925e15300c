#include "touchshell/sense/segmentation.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <random>

namespace touchshell::sense {
namespace {

// Frames of a gradient background with noise of sigma 1.5 DN.
cv::Mat noisy_background(uint32_t seed) {
  cv::Mat f(120, 160, CV_8UC1);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 1.5);
  for (int y = 0; y < f.rows; ++y) {
    for (int x = 0; x < f.cols; ++x) f.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(40 + x / 4.0 + noise(rng));
  }
  return f;
}

BackgroundModel learnt() {
  std::vector<cv::Mat> frames;
  for (uint32_t i = 0; i < 8; ++i) frames.push_back(noisy_background(i));
  auto m = BackgroundModel::learn(frames, {});
  if (!m) throw std::runtime_error(m.error().message);
  return std::move(*m);
}

TEST(BackgroundModel, LearnsTheMeanAndTheNoise) {
  const BackgroundModel m = learnt();
  EXPECT_NEAR(m.mean().at<float>(60, 80), 60, 1.5);
  EXPECT_NEAR(cv::mean(m.noise())[0], 1.5, 0.4);
  // The limit sits min_threshold_dn (10) above the mean where the noise is small.
  EXPECT_NEAR(m.limit().at<uint8_t>(60, 80), 70, 2);
}

TEST(Segment, FindsBrightSpotsWithTheirCentroidsAndNothingInTheNoise) {
  const BackgroundModel m = learnt();
  cv::Mat frame = noisy_background(100);
  auto none = segment(frame, m, {});
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->blobs.empty());
  // Two touches: a bright disc at (40.3, 30.7) and a larger one at (110, 80); one stray pixel.
  cv::Mat spots(frame.size(), CV_32F, cv::Scalar(0));
  cv::circle(spots, cv::Point(40, 31), 3, cv::Scalar(60), cv::FILLED);
  cv::circle(spots, cv::Point(110, 80), 6, cv::Scalar(40), cv::FILLED);
  spots.at<float>(10, 150) = 80;
  cv::GaussianBlur(spots, spots, cv::Size(5, 5), 1.0);
  cv::Mat f32;
  frame.convertTo(f32, CV_32F);
  cv::Mat with;
  cv::Mat(f32 + spots).convertTo(with, CV_8U);
  auto found = segment(with, m, {});
  ASSERT_TRUE(found);
  ASSERT_EQ(found->blobs.size(), 2u);
  EXPECT_GE(found->rejected_small, 1);  // the stray pixel
  EXPECT_NEAR(found->blobs[0].centroid.x(), 110, 0.3);  // largest first
  EXPECT_NEAR(found->blobs[0].centroid.y(), 80, 0.3);
  EXPECT_NEAR(found->blobs[1].centroid.x(), 40, 0.3);
  EXPECT_NEAR(found->blobs[1].centroid.y(), 31, 0.3);
  EXPECT_GT(found->blobs[1].peak_dn, 20);
  EXPECT_GE(cv::countNonZero(foreground_mask(with, m)), static_cast<int>(found->blobs[0].area_px + found->blobs[1].area_px) + 1);
}

// The scan tests 64 pixels at a time: spots on either side of those blocks' edges, across
// them, and in the short block at the end of a 160-pixel row are each found whole.
TEST(Segment, FindsEveryBrightPixelWhereverItLiesInTheRow) {
  const BackgroundModel m = learnt();
  cv::Mat frame;
  m.mean().convertTo(frame, CV_8U);  // the background itself: nothing above the limit
  const int starts[] = {0, 20, 61, 64, 126, 150, 157};
  for (int k = 0; k < 7; ++k) {
    for (int y = 10 + 12 * k; y < 12 + 12 * k; ++y) {
      for (int x = starts[k]; x < starts[k] + 3; ++x) frame.at<uint8_t>(y, x) = 220;
    }
  }
  auto found = segment(frame, m, {});
  ASSERT_TRUE(found);
  ASSERT_EQ(found->blobs.size(), 7u);
  for (const Blob& b : found->blobs) EXPECT_EQ(b.area_px, 6);
  EXPECT_EQ(cv::countNonZero(foreground_mask(frame, m)), 42);
  EXPECT_EQ(found->rejected_small + found->rejected_large, 0);
}

TEST(Segment, JoinsDiagonalNeighboursAndSeparatesGaps) {
  const BackgroundModel m = learnt();
  cv::Mat frame = noisy_background(101);
  // A diagonal line (8-connected: one blob) and, two rows below a gap, a short bar.
  for (int k = 0; k < 8; ++k) frame.at<uint8_t>(50 + k, 20 + k) = 200;
  for (int x = 60; x < 70; ++x) frame.at<uint8_t>(60, x) = 200;
  for (int x = 60; x < 70; ++x) frame.at<uint8_t>(62, x) = 200;
  auto found = segment(frame, m, {});
  ASSERT_TRUE(found);
  ASSERT_EQ(found->blobs.size(), 3u);
  EXPECT_EQ(found->blobs[0].area_px, 10);
  EXPECT_EQ(found->blobs[1].area_px, 10);
  EXPECT_EQ(found->blobs[2].area_px, 8);
}

// Adds a Gaussian glow of `peak` DN and sigma `sigma` px at (x, y).
void add_glow(cv::Mat& frame, double x, double y, double peak, double sigma) {
  for (int v = 0; v < frame.rows; ++v) {
    for (int u = 0; u < frame.cols; ++u) {
      const double d2 = (u - x) * (u - x) + (v - y) * (v - y);
      frame.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(frame.at<uint8_t>(v, u) + peak * std::exp(-0.5 * d2 / (sigma * sigma)));
    }
  }
}

TEST(Segment, SplitsGlowsThatRunIntoOneAnotherAtTheirSaddle) {
  const BackgroundModel m = learnt();
  cv::Mat frame = noisy_background(300);
  // Two glows 3 sigma apart, one brighter: above the threshold they are one connected blob.
  add_glow(frame, 60, 60, 90, 6);
  add_glow(frame, 78, 60, 60, 6);
  auto seg = segment(frame, m, {});
  ASSERT_TRUE(seg);
  ASSERT_EQ(seg->blobs.size(), 2u);
  std::vector<double> xs{seg->blobs[0].centroid.x(), seg->blobs[1].centroid.x()};
  std::sort(xs.begin(), xs.end());
  EXPECT_NEAR(xs[0], 60, 2.5);  // each part's centroid near its own glow (the split biases a little)
  EXPECT_NEAR(xs[1], 78, 2.5);
  // Turned off, they stay one.
  BlobOptions joined;
  joined.split_prominence = 1;
  auto one = segment(frame, m, joined);
  ASSERT_TRUE(one);
  EXPECT_EQ(one->blobs.size(), 1u);
}

TEST(Segment, DoesNotSplitOneGlowAtItsNoise) {
  const BackgroundModel m = learnt();
  for (uint32_t seed = 400; seed < 420; ++seed) {
    cv::Mat frame = noisy_background(seed);
    add_glow(frame, 80, 60, 70, 7);  // a wide, flat top, where noise makes many local maxima
    auto seg = segment(frame, m, {});
    ASSERT_TRUE(seg);
    EXPECT_EQ(seg->blobs.size(), 1u) << "seed " << seed;
  }
}

TEST(Segment, RefusesAFrameOfAnotherSize) {
  const BackgroundModel m = learnt();
  auto r = segment(cv::Mat(100, 100, CV_8UC1, cv::Scalar(0)), m, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("100x100, the background 160x120"), std::string::npos) << r.error().message;
}

TEST(BackgroundModel, AdaptsWhereNoTouchIsAndNotUnderOne) {
  BackgroundModel m = learnt();
  const float under_touch = m.mean().at<float>(10, 10);
  cv::Mat brighter = noisy_background(7) + cv::Scalar(20);
  cv::Mat foreground(brighter.size(), CV_8UC1, cv::Scalar(0));
  foreground(cv::Rect(0, 0, 20, 20)).setTo(255);
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(m.adapt(brighter, foreground));
  // 200 frames at 2 % leave 1.8 % of the old mean: it follows the drift (to this frame's
  // noisy value), but not under the touch.
  EXPECT_NEAR(m.mean().at<float>(60, 80), brighter.at<uint8_t>(60, 80), 0.5);
  EXPECT_EQ(m.mean().at<float>(10, 10), under_touch);
  EXPECT_GT(m.limit().at<uint8_t>(60, 80), 85);  // the limit moved with the mean
  EXPECT_FALSE(m.adapt(brighter, cv::Mat()));  // a mask of the wrong size is an error
}

// The one-pass adaptation does what OpenCV's calls for it do: accumulateWeighted where no
// touch is, then the limit as the mean plus the threshold, rounded to 8 bits and saturated.
TEST(BackgroundModel, AdaptsAsAccumulateWeightedAndTheLimitAsTheMeanPlusTheThreshold) {
  BackgroundOptions options;
  options.adapt_rate = 0.3;  // large, so that one step moves the mean well past rounding
  std::vector<cv::Mat> frames;
  for (uint32_t i = 0; i < 8; ++i) frames.push_back(noisy_background(i));
  auto learnt_model = BackgroundModel::learn(frames, options);
  ASSERT_TRUE(learnt_model);
  BackgroundModel& m = *learnt_model;
  cv::Mat expected_mean = m.mean().clone();
  // Bright enough in places that mean plus threshold passes 255 and saturates.
  cv::Mat frame = noisy_background(9);
  frame(cv::Rect(100, 0, 60, 30)).setTo(255);
  cv::Mat foreground(frame.size(), CV_8UC1, cv::Scalar(0));
  foreground(cv::Rect(3, 5, 37, 21)).setTo(255);  // across the 16-pixel blocks' edges
  for (int step = 0; step < 10; ++step) {
    cv::Mat f;
    frame.convertTo(f, CV_32F);
    cv::accumulateWeighted(f, expected_mean, options.adapt_rate, foreground == 0);
    ASSERT_TRUE(m.adapt(frame, foreground));
  }
  cv::Mat threshold = cv::max(m.noise() * options.sigma_factor, options.min_threshold_dn), expected_limit;
  cv::Mat(expected_mean + threshold).convertTo(expected_limit, CV_8U);
  EXPECT_LT(cv::norm(m.mean(), expected_mean, cv::NORM_INF), 1e-4);
  EXPECT_EQ(cv::norm(m.limit(), expected_limit, cv::NORM_INF), 0);
  EXPECT_EQ(m.limit().at<uint8_t>(10, 130), 255);
}

}  // namespace
}  // namespace touchshell::sense
