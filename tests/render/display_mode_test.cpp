// KMS mode selection, without hardware: requested, then preferred, then largest.
#include "touchshell/render/display_mode.h"

#include <gtest/gtest.h>

namespace touchshell::render {
namespace {

const std::vector<DisplayMode> kOffered{
    {1280, 720, 60.0, false, "1280x720"}, {1920, 1080, 59.94, false, "1920x1080"}, {1920, 1080, 30.0, false, "1920x1080"},
    {1024, 768, 60.0, true, "1024x768"},  {3840, 2160, 30.0, false, "3840x2160"},
};

TEST(ChooseMode, TakesTheRequestedModeWithARateWithinHalfAHertz) {
  const auto c = choose_mode(kOffered, {1920, 1080}, 60);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->index, 1u);  // 59.94 Hz is 60
  EXPECT_EQ(c->reason, "requested");
}

TEST(ChooseMode, TheRequestedSizeAtAnotherRateBeforeAnyOtherSize) {
  const auto c = choose_mode(kOffered, {1920, 1080}, 120);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->index, 1u);  // the fastest 1920x1080
  EXPECT_NE(c->reason.find("1920x1080 at 120 Hz was not offered"), std::string::npos) << c->reason;
}

TEST(ChooseMode, FallsBackToThePreferredThenToTheLargest) {
  auto c = choose_mode(kOffered, {800, 600}, 60);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->index, 3u);
  EXPECT_EQ(c->reason.rfind("preferred", 0), 0u) << c->reason;
  std::vector<DisplayMode> none_preferred = kOffered;
  none_preferred[3].preferred = false;
  c = choose_mode(none_preferred, {800, 600}, 60);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->index, 4u);  // 3840x2160
  EXPECT_EQ(c->reason.rfind("largest", 0), 0u) << c->reason;
  EXPECT_FALSE(choose_mode({}, {1920, 1080}, 60));
}

}  // namespace
}  // namespace touchshell::render
