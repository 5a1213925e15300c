#pragma once
// The printed board that camera calibration looks at: a checkerboard, or a ChArUco board (a
// checkerboard with an ArUco marker in each white square, so that every corner is known by
// its number and a board seen only in part still counts). Described in the board file
// ("calibration_target", and the sim jig's "sim.jig"), on the command line, and in reports.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "touchshell/core/result.h"

namespace touchshell {

enum class BoardPattern { checkerboard, charuco };
const char* to_string(BoardPattern pattern);
std::optional<BoardPattern> board_pattern(std::string_view name);

// Named for the checkerboard it first was; it describes either kind of board.
struct CheckerboardSpec {
  CheckerboardSpec() = default;
  CheckerboardSpec(int across, int down, double square) : squares_x(across), squares_y(down), square_mm(square) {}

  int squares_x = 0, squares_y = 0;  // squares; the inner corners are one fewer each way
  double square_mm = 0;
  BoardPattern pattern = BoardPattern::checkerboard;
  double marker_mm = 0;    // ChArUco: the side of a marker, under square_mm
  std::string dictionary;  // ChArUco: OpenCV's predefined dictionary, e.g. "DICT_5X5_100"
  int inner_x() const { return squares_x - 1; }
  int inner_y() const { return squares_y - 1; }
  int corner_count() const { return inner_x() * inner_y(); }
  bool charuco() const { return pattern == BoardPattern::charuco; }
};

// OpenCV's predefined ArUco dictionaries. `opencv_id` is the value of OpenCV's
// cv::aruco::PREDEFINED_DICTIONARY_NAME (checked against OpenCV in calib's tests); `markers`,
// how many markers it holds.
struct ArucoDictionary {
  std::string_view name;
  int opencv_id;
  int markers;
};
const std::vector<ArucoDictionary>& aruco_dictionaries();
const ArucoDictionary* aruco_dictionary(std::string_view name);

inline constexpr std::string_view kDefaultArucoDictionary = "DICT_5X5_100";

// The markers a ChArUco board prints: one in every white square.
int charuco_marker_count(const CheckerboardSpec& spec);

// Whether the board can be calibrated on, with what is wrong named for people.
Status check(const CheckerboardSpec& spec);

// For people: "a 10 x 7 checkerboard of 15 mm squares", "a 10 x 7 ChArUco board of 15 mm
// squares, 11 mm DICT_5X5_100 markers".
std::string describe(const CheckerboardSpec& spec);

}  // namespace touchshell
