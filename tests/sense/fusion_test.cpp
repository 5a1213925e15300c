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
    EXPECT_GT(t.peak_ratio, FusionOptions{}.min_peak_ratio);
    EXPECT_FALSE(t.hover);
    EXPECT_GT(t.area_mm2, 5);
    EXPECT_LT(t.area_mm2, 400);
  }
}

TEST(Fusion, AHoveringFingerIsNoTouch) {
  for (const char* spot : {"left_cheek", "forehead", "nose_tip"}) {
    // 2 mm above counts as a touch on the sim rig (its peak ratio, 2.2 to 2.7, overlaps the
    // lowest contacts'; docs/sensing.md).
    for (double height : {5.0, 10.0}) {
      SCOPED_TRACE(std::string(spot) + " at " + std::to_string(height) + " mm");
      const Fusion f = bench().sense(fingers({{spot, height}}), 100'000'000);
      EXPECT_TRUE(f.touches.empty());
      if (height <= 5) {
        // Seen, and rejected for being too faint for contact, not missed.
        ASSERT_FALSE(f.rejected.empty());
        EXPECT_TRUE(f.rejected.front().hover);
        EXPECT_LT(f.rejected.front().peak_ratio, FusionOptions{}.min_peak_ratio);
      }
    }
  }
}

// Two fingertips 20 mm apart: their glows run into one another above the threshold, and
// segmentation splits them at the saddle.
TEST(Fusion, TwoFingersSideBySideAreTwoTouches) {
  ASSERT_TRUE(bench().rig->set_scenario(fingers({{"left_cheek", 0.0}}), 0));
  const auto cheek = bench().rig->truth().actors_at(100'000'000).at(0);
  ASSERT_TRUE(cheek.pro2);
  const auto right = bench().lut->projector_at(*cheek.pro2 + Eigen::Vector2d(10, 0));
  const auto here = bench().lut->projector_at(*cheek.pro2);
  ASSERT_TRUE(right && here);
  const double px_per_mm = 10.0 / (right->gfx3 - here->gfx3).norm();
  sim::Scenario s;
  for (double side : {-1.0, 1.0}) {
    const Eigen::Vector2d at = *cheek.pro2 + Eigen::Vector2d(side * 10 * px_per_mm, 0);
    s.actors.push_back({side < 0 ? "a" : "b", sim::ActorKind::finger, false, {{0.0, sim::Pro2Target{at}, 0.0}, {1.0, std::nullopt, std::nullopt}}});
  }
  const Fusion f = bench().sense(s, 100'000'000);
  ASSERT_EQ(f.touches.size(), 2u);
  const auto truth = bench().rig->truth().actors_at(100'000'000);
  for (const auto& actor : truth) {
    const double nearest = std::min((f.touches[0].gfx3.cast<double>() - actor.contact_gfx3).norm(),
                                    (f.touches[1].gfx3.cast<double>() - actor.contact_gfx3).norm());
    EXPECT_LT(nearest, 2.0) << actor.name;  // each finger has its touch
  }
}

TEST(Fusion, TwoFingersAreTwoTouches) {
  const Fusion f = bench().sense(fingers({{"left_cheek", 0.0}, {"right_cheek", 0.0}}), 100'000'000);
  ASSERT_EQ(f.touches.size(), 2u);
  EXPECT_GT((f.touches[0].gfx3 - f.touches[1].gfx3).norm(), 50);
}

}  // namespace
}  // namespace touchshell::sense
