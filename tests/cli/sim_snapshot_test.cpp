// touchshell sim snapshot: camera images and the ground truth beside them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

namespace touchshell {
namespace {

using nlohmann::json;

TEST(SimSnapshot, WritesEachCameraAndTheTruthOfAScenario) {
  testing::TempDir dir;
  auto result = testing::run_program(
      {TOUCHSHELL_TOOL_PATH, "sim", "snapshot", "--board", (testing::source_dir() / "board/sim").string(), "--mode", "ir",
       "--scenario", (testing::source_dir() / "board/sim/scenarios/touch-and-hover.json").string(), "--out",
       dir.path().string()});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  for (const char* cam : {"cam0", "cam1", "cam2", "cam3"}) {
    const cv::Mat image = cv::imread((dir / (std::string(cam) + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(image.empty()) << cam;
    EXPECT_EQ(image.type(), CV_8UC1);
    EXPECT_EQ(image.size(), cv::Size(640, 480));
    double lo, hi;
    cv::minMaxLoc(image, &lo, &hi);
    EXPECT_GT(hi, 120) << cam << ": the fingers in contact are bright";
  }
  EXPECT_FALSE(cv::imread((dir / "cameras.png").string()).empty());
  const json truth = json::parse(testing::read_file(dir / "truth.json"));
  EXPECT_EQ(truth.at("mode"), "ir");
  ASSERT_EQ(truth.at("actors").size(), 5u);
  for (const auto& a : truth.at("actors")) EXPECT_EQ(a.at("contact_gfx3_mm").size(), 3u);
  EXPECT_EQ(truth.at("cameras").size(), 4u);
}

TEST(SimSnapshot, RefusesAnUnreadablePattern) {
  testing::TempDir dir;
  auto result = testing::run_program({TOUCHSHELL_TOOL_PATH, "sim", "snapshot", "--board",
                                      (testing::source_dir() / "board/sim").string(), "--mode", "visible", "--pattern",
                                      (dir / "none.png").string(), "--out", dir.path().string()});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("none.png: cannot read the pattern image"), std::string::npos) << result.err;
}

}  // namespace
}  // namespace touchshell
