#pragma once
// Golden-image comparison for the rendering tests (tests/render, tests/patient).
//
// Tolerance: llvmpipe is deterministic, so on one Mesa an image matches its golden file to
// the bit; another Mesa or GPU may round texture filtering and triangle edges differently,
// moving edges by up to a pixel. So: the mean difference under 1.5 grey levels, and under
// 0.5 % of pixels off by more than 48. A lid, a lip or an iris moved by a couple of
// millimetres changes far more. TOUCHSHELL_UPDATE_GOLDEN=1 rewrites the file instead; a
// failing image is written to the temp folder as <name>-actual.png.

#include <filesystem>
#include <opencv2/core.hpp>

namespace touchshell::testing {

void expect_matches_golden(const std::filesystem::path& golden_file, const cv::Mat& image);

// The mean absolute difference of two BGR images in a box, over the channels.
double mean_difference(const cv::Mat& a, const cv::Mat& b, const cv::Rect& box);

}  // namespace touchshell::testing
