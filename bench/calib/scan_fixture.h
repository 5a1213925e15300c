#pragma once
// The captured scan of the default rig, made once and shared by the calib benchmarks.
#include <cstdio>
#include <cstdlib>
#include <opencv2/core.hpp>

#include "touchshell/calib/scan.h"
#include "touchshell/calib/scan_capture.h"
#include "touchshell/core/board.h"
#include "touchshell/sim/rig.h"

namespace touchshell::calib {

struct Fixture {
  CameraModel projector;           // the true projector (benchmarks may read the truth)
  Rigid3d projector_from_gfx3;
  CircleGrid grid{CirclePatternOptions{}};
  std::vector<std::map<std::string, cv::Mat>> images;  // per camera
  std::vector<CameraFileEntry> cameras;                // the true cameras (benchmarks may)
};

inline Fixture& fixture() {
  static Fixture* f = [] {
    cv::setNumThreads(1);
    auto* fx = new Fixture;
    auto board = load_board(std::filesystem::path(TOUCHSHELL_SOURCE_DIR) / "board/sim/board.json");
    SteppedClock clock;
    auto rig = board ? sim::Rig::create(*board, clock) : Result<std::unique_ptr<sim::Rig>>(board.error());
    if (!rig) {
      std::fprintf(stderr, "%s\n", rig.error().message.c_str());
      std::exit(1);
    }
    const std::vector<CameraSource*> sources = (*rig)->camera_sources();
    (void)start_cameras(sources);
    auto capture = capture_patterns(sources, (*rig)->projector(), (*rig)->gpio_lines(), fx->grid.patterns(), {}, {});
    if (!capture) {
      std::fprintf(stderr, "%s\n", capture.error().message.c_str());
      std::exit(1);
    }
    fx->images.resize(sources.size());
    for (const auto& [name, per_camera] : capture->images) {
      for (size_t c = 0; c < per_camera.size(); ++c) fx->images[c][name] = per_camera[c];
    }
    const Rigid3d rig_from_gfx3 = (*rig)->truth().gfx3_from_rig().inverse();
    for (const auto& c : (*rig)->truth().cameras()) fx->cameras.push_back({c.name, c.model, c.camera_from_rig * rig_from_gfx3});
    fx->projector = (*rig)->truth().projector().model;
    fx->projector_from_gfx3 = (*rig)->truth().projector().projector_from_rig * rig_from_gfx3;
    return fx;
  }();
  return *f;
}

}  // namespace touchshell::calib
