// Sensing end to end on the simulated rig: IR frames in, touches out. The lookup table is
// built from the true cameras, projector and shell (tests may read the truth), so that these
// tests measure sensing alone.
#include "touchshell/sense/fusion.h"

#include <gtest/gtest.h>

#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sim/rig.h"

namespace touchshell::sense {
namespace {

struct Bench {
  SteppedClock clock;
  std::unique_ptr<sim::Rig> rig;
  std::optional<LookupTable> lut;
  std::vector<BackgroundModel> backgrounds;
  ProjectorGrid grid;

  Bench() {
    auto board = load_board(testing::source_dir() / "board/sim");
    if (!board) throw std::runtime_error(board.error().message);
    auto r = sim::Rig::create(*board, clock);
    if (!r) throw std::runtime_error(r.error().message);
    rig = std::move(*r);
    if (!set_ir_mode(rig->gpio_lines(), true)) throw std::runtime_error("IR mode");
    auto built = eval::true_lookup_table(rig->truth(), "sim");
    if (!built) throw std::runtime_error(built.error().message);
    lut.emplace(std::move(*built));
    grid = ProjectorGrid::for_table(*lut, 4);
    for (size_t c = 0; c < rig->camera_count(); ++c) {
      std::vector<cv::Mat> frames;
      for (uint64_t k = 0; k < 6; ++k) frames.push_back(rig->render(c, 0, 1000 + k));
      auto m = BackgroundModel::learn(frames, {});
      if (!m) throw std::runtime_error(m.error().message);
      backgrounds.push_back(std::move(*m));
    }
  }

  Fusion sense(const sim::Scenario& scenario, Nanoseconds t) {
    EXPECT_TRUE(rig->set_scenario(scenario, 0));
    std::vector<ProjectedBlob> blobs;
    for (size_t c = 0; c < rig->camera_count(); ++c) {
      const cv::Mat frame = rig->render(c, t, 7);
      auto seg = segment(frame, backgrounds[c], {});
      EXPECT_TRUE(seg) << seg.error().message;
      for (const Blob& b : seg->blobs) {
        if (auto p = project_blob(b, static_cast<int>(c), *lut, grid)) blobs.push_back(*p);
      }
    }
    auto fused = fuse(blobs, *lut, grid, {});
    EXPECT_TRUE(fused) << fused.error().message;
    return *fused;
  }
};

Bench& bench() {
  static Bench* b = new Bench;
  return *b;
}

sim::Scenario fingers(const std::vector<std::pair<std::string, double>>& spots_and_heights) {
  sim::Scenario s;
  for (const auto& [spot, height] : spots_and_heights) {
    s.actors.push_back({spot, sim::ActorKind::finger, false, {{0.0, sim::SpotTarget{spot}, height}, {1.0, std::nullopt, std::nullopt}}});
  }
  return s;
}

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
