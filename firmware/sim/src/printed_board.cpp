#include "printed_board.h"

#include <cmath>
#include <opencv2/aruco/charuco.hpp>

namespace touchshell::sim {
namespace {

constexpr float kBlack = 0.1f, kWhite = 0.95f;
constexpr int kTexelsPerSquare = 100;  // 0.15 mm on a 15 mm square: far under a camera pixel there

}  // namespace

PrintedBoard::PrintedBoard(const CheckerboardSpec& spec) : spec_(spec) {
  const float s = static_cast<float>(spec.square_mm);
  // Half a square of white paper around the squares, as printed boards have.
  x_min_ = -1.5f * s;
  x_max_ = (static_cast<float>(spec.squares_x) - 0.5f) * s;
  y_min_ = -1.5f * s;
  y_max_ = (static_cast<float>(spec.squares_y) - 0.5f) * s;
  if (spec.charuco()) {
    const ArucoDictionary* d = aruco_dictionary(spec.dictionary);
    const auto dictionary = cv::aruco::getPredefinedDictionary(d != nullptr ? d->opencv_id : 0);
    const auto board = cv::aruco::CharucoBoard::create(spec.squares_x, spec.squares_y, s, static_cast<float>(spec.marker_mm), dictionary);
    // OpenCV draws the board with its first square's outer corner at the image's origin,
    // rows down: board point (x, y) in OpenCV's frame is texel (x, y) * scale.
    board->draw(cv::Size(spec.squares_x * kTexelsPerSquare, spec.squares_y * kTexelsPerSquare), markers_, 0, 1);
    texels_per_mm_ = kTexelsPerSquare / s;
  }
}

float PrintedBoard::reflectance(float x, float y) const {
  if (!(x >= x_min_ && x <= x_max_ && y >= y_min_ && y <= y_max_)) return -1;
  const float s = static_cast<float>(spec_.square_mm);
  // Square (0, 0) is black and its inner corner is the origin, as in OpenCV's boards.
  const int col = static_cast<int>(std::floor(x / s)) + 1;
  const int row = static_cast<int>(std::floor(y / s)) + 1;
  if (col < 0 || row < 0 || col >= spec_.squares_x || row >= spec_.squares_y) return kWhite;
  if ((col + row) % 2 == 0) return kBlack;
  if (markers_.empty()) return kWhite;
  // A white square: OpenCV's board frame starts at the first square's outer corner.
  const int u = std::min(markers_.cols - 1, static_cast<int>((x + s) * texels_per_mm_));
  const int v = std::min(markers_.rows - 1, static_cast<int>((y + s) * texels_per_mm_));
  return markers_.at<uint8_t>(v, u) < 128 ? kBlack : kWhite;
}

}  // namespace touchshell::sim
