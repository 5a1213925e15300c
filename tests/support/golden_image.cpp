#include "golden_image.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace touchshell::testing {

void expect_matches_golden(const std::filesystem::path& file, const cv::Mat& image) {
  const std::string name = file.stem().string();
  if (const char* update = std::getenv("TOUCHSHELL_UPDATE_GOLDEN"); update != nullptr && std::string(update) == "1") {
    std::filesystem::create_directories(file.parent_path());
    ASSERT_TRUE(cv::imwrite(file.string(), image));
    return;
  }
  const cv::Mat golden = cv::imread(file.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(golden.empty()) << file << " is missing (make it with TOUCHSHELL_UPDATE_GOLDEN=1)";
  ASSERT_EQ(golden.size(), image.size());
  cv::Mat d, grey;
  cv::absdiff(golden, image, d);
  cv::cvtColor(d, grey, cv::COLOR_BGR2GRAY);
  const double mean = cv::mean(grey)[0];
  const double far = static_cast<double>(cv::countNonZero(grey > 48)) / static_cast<double>(grey.total());
  EXPECT_LT(mean, 1.5) << name;
  EXPECT_LT(far, 0.005) << name;
  if (mean >= 1.5 || far >= 0.005) cv::imwrite((std::filesystem::temp_directory_path() / (name + "-actual.png")).string(), image);
}

double mean_difference(const cv::Mat& a, const cv::Mat& b, const cv::Rect& box) {
  cv::Mat d;
  cv::absdiff(a(box), b(box), d);
  const cv::Scalar m = cv::mean(d);
  return (m[0] + m[1] + m[2]) / 3;
}

}  // namespace touchshell::testing
