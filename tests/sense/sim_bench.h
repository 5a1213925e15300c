#pragma once
// The default sim rig with its true lookup table and learnt backgrounds, shared by the
// sensing tests: the table is built from the truth (tests may read it) so that these tests
// measure sensing alone.
#include <gtest/gtest.h>

#include "test_support.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/eval/calibration_eval.h"
#include "touchshell/sense/fusion.h"
#include "touchshell/sim/rig.h"

namespace touchshell::sense::testing_rig {

struct Bench {
  SteppedClock clock;
  std::unique_ptr<sim::Rig> rig;
  std::shared_ptr<const LookupTable> lut;
  std::vector<BackgroundModel> backgrounds;
  ProjectorGrid grid;
  std::vector<CameraToProjector> pixels;  // per camera

  Bench() {
    auto board = load_board(testing::source_dir() / "board/sim");
    if (!board) throw std::runtime_error(board.error().message);
    auto r = sim::Rig::create(*board, clock);
    if (!r) throw std::runtime_error(r.error().message);
    rig = std::move(*r);
    if (!set_ir_mode(rig->gpio_lines(), true)) throw std::runtime_error("IR mode");
    auto built = eval::true_lookup_table(rig->truth(), "sim");
    if (!built) throw std::runtime_error(built.error().message);
    lut = std::make_shared<const LookupTable>(std::move(*built));
    grid = ProjectorGrid::for_table(*lut, 4);
    for (int c = 0; c < lut->camera_count(); ++c) pixels.push_back(CameraToProjector::of(*lut, c));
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
        if (auto p = project_blob(b, static_cast<int>(c), pixels[c], *lut, grid)) blobs.push_back(*p);
      }
    }
    auto fused = fuse(blobs, *lut, grid, {});
    EXPECT_TRUE(fused) << fused.error().message;
    return *fused;
  }
};

inline Bench& bench() {
  static Bench* b = new Bench;
  return *b;
}

inline sim::Scenario fingers(const std::vector<std::pair<std::string, double>>& spots_and_heights) {
  sim::Scenario s;
  for (const auto& [spot, height] : spots_and_heights) {
    s.actors.push_back({spot, sim::ActorKind::finger, false, {{0.0, sim::SpotTarget{spot}, height}, {1.0, std::nullopt, std::nullopt}}});
  }
  return s;
}

}  // namespace touchshell::sense::testing_rig
