// The calibration board's description: what can be printed and calibrated on, said for people.
#include "touchshell/core/calibration_target.h"

#include <gtest/gtest.h>

namespace touchshell {
namespace {

CheckerboardSpec charuco(int across, int down, double square, double marker, std::string dictionary) {
  CheckerboardSpec spec(across, down, square);
  spec.pattern = BoardPattern::charuco;
  spec.marker_mm = marker;
  spec.dictionary = std::move(dictionary);
  return spec;
}

TEST(CalibrationTarget, AChessboardNeedsThreeByThreeSquaresOfAPositiveSize) {
  EXPECT_TRUE(check(CheckerboardSpec(10, 7, 15)));
  EXPECT_EQ(describe(CheckerboardSpec(10, 7, 15)), "a 10 x 7 checkerboard of 15 mm squares");
  EXPECT_FALSE(check(CheckerboardSpec(2, 7, 15)));
  EXPECT_FALSE(check(CheckerboardSpec(10, 7, 0)));
  EXPECT_EQ(CheckerboardSpec(10, 7, 15).corner_count(), 54);
}

TEST(CalibrationTarget, AChArUcoBoardsMarkersFitTheirSquaresAndTheirDictionary) {
  EXPECT_TRUE(check(charuco(8, 6, 20, 15, "DICT_4X4_50")));
  EXPECT_EQ(describe(charuco(8, 6, 20, 15, "DICT_4X4_50")), "a 8 x 6 ChArUco board of 20 mm squares, 15 mm DICT_4X4_50 markers");
  EXPECT_EQ(charuco_marker_count(charuco(8, 6, 20, 15, "DICT_4X4_50")), 24);
  auto big = check(charuco(12, 10, 20, 15, "DICT_4X4_50"));
  ASSERT_FALSE(big);
  EXPECT_NE(big.error().message.find("the board prints 60 markers but DICT_4X4_50 holds 50"), std::string::npos) << big.error().message;
  EXPECT_FALSE(check(charuco(8, 6, 20, 20, "DICT_4X4_50"))) << "a marker as big as its square";
  auto unknown = check(charuco(8, 6, 20, 15, "DICT_3X3"));
  ASSERT_FALSE(unknown);
  EXPECT_NE(unknown.error().message.find("unknown ArUco dictionary \"DICT_3X3\" (use one of DICT_4X4_50, "), std::string::npos)
      << unknown.error().message;
}

TEST(CalibrationTarget, PatternNamesGoBothWays) {
  for (BoardPattern p : {BoardPattern::checkerboard, BoardPattern::charuco}) EXPECT_EQ(board_pattern(to_string(p)), p);
  EXPECT_FALSE(board_pattern("circles"));
  ASSERT_NE(aruco_dictionary("DICT_APRILTAG_36h11"), nullptr);
  EXPECT_EQ(aruco_dictionary("DICT_APRILTAG_36h11")->markers, 587);
}

}  // namespace
}  // namespace touchshell
