// Sensing end to end on the simulated rig: IR frames in, touches out. The lookup table is
// built from the true cameras, projector and shell (tests may read the truth), so that these
// tests measure sensing alone.
#include "touchshell/sense/fusion.h"

#include <gtest/gtest.h>

#include "sim_bench.h"

namespace touchshell::sense {
namespace {

using testing_rig::bench;
using testing_rig::fingers;

TEST(Fusion, NoFingerNoTouch) {
  const Fusion f = bench().sense(sim::Scenario{}, 100'000'000);
  EXPECT_TRUE(f.touches.empty());
}

TEST(Fusion, AFingerOnTheFaceIsOneTouchWhereItIs) {
  for (const char* spot : {"left_cheek", "forehead", "chin", "right_temple"}) {
    SCOPED_TRACE(spot);
    const auto scenario = fingers({{spot, 0.0}});
    const Fusion f = bench().sense(scenario, 100'000'000);
    ASSERT_EQ(f.touches.size(), 1u);
    const auto actors = bench().rig->truth().actors_at(100'000'000);
    const Touch& t = f.touches[0];
    // Measured: 0.03 to 0.27 mm, 0.2 to 0.9 projector px (a projector pixel is about 0.16 mm).
    EXPECT_LT((t.gfx3.cast<double>() - actors[0].contact_gfx3).norm(), 0.6);
    ASSERT_TRUE(actors[0].pro2);
    EXPECT_LT((t.pro2 - *actors[0].pro2).norm(), 2.0);
    EXPECT_GE(t.cameras.size(), 2u);
    EXPECT_GT(t.peak_ratio, 3.0);
    EXPECT_FALSE(t.hover);
    EXPECT_GT(t.area_mm2, 5);
    EXPECT_LT(t.area_mm2, 400);
  }
}

TEST(Fusion, AHoveringFingerIsNoTouch) {
  for (const char* spot : {"left_cheek", "forehead", "nose_tip"}) {
    for (double height : {2.0, 5.0, 10.0}) {
      SCOPED_TRACE(std::string(spot) + " at " + std::to_string(height) + " mm");
      const Fusion f = bench().sense(fingers({{spot, height}}), 100'000'000);
      EXPECT_TRUE(f.touches.empty());
      if (height <= 5) {
        // Seen, and rejected for being too faint for contact, not missed.
        ASSERT_FALSE(f.rejected.empty());
        EXPECT_TRUE(f.rejected.front().hover);
        EXPECT_LT(f.rejected.front().peak_ratio, 3.0);
      }
    }
  }
}

TEST(Fusion, TwoFingersAreTwoTouches) {
  const Fusion f = bench().sense(fingers({{"left_cheek", 0.0}, {"right_cheek", 0.0}}), 100'000'000);
  ASSERT_EQ(f.touches.size(), 2u);
  EXPECT_GT((f.touches[0].gfx3 - f.touches[1].gfx3).norm(), 50);
}

}  // namespace
}  // namespace touchshell::sense
