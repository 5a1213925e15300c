#include "touchshell/calib/lut_builder.h"

#include <gtest/gtest.h>

#include <random>

#include "bowl_mesh.h"

namespace touchshell::calib {
namespace {

struct Rig {
  // A dome 60 mm high and 200 mm across at z = 300..360 mm, seen from around the origin.
  TriangleMesh surface = testing::bowl_mesh(80, 100, 360, 60, 50);
  LutInput input;
  Rig() {
    // cam0 at the origin sees all of the dome; cam1 looks away to the right and sees only
    // part of it.
    input.cameras.push_back({"cam0", CameraModel({160, 120}, {150, 150, 79.5, 59.5}), Rigid3d()});
    input.cameras.push_back({"cam1", CameraModel({160, 120}, {300, 300, 79.5, 59.5}),
                             camera_from_world_look_at({60, 0, 0}, {90, 0, 300}, {0, -1, 0})});
    input.projector = {"proj", CameraModel({320, 180}, {400, 400, 159.5, 89.5}, {0.01, 0, 0, 0, 0}),
                       camera_from_world_look_at({0, -20, -20}, {0, 0, 320}, {0, -1, 0})};
    input.surface = &surface;
    input.board_id = "test-board";
    input.calibration_id = "test-calibration";
  }
};

LookupTable built(const Rig& rig) {
  auto lut = build_lookup_table(rig.input, {.threads = 2});
  EXPECT_TRUE(lut) << lut.error().message;
  return std::move(*lut);
}

TEST(BuildLookupTable, CameraEntriesLieOnTheirRaysAndProjectWhereTheyAre) {
  const Rig rig;
  const LookupTable lut = built(rig);
  ASSERT_EQ(lut.camera_count(), 2);
  const CameraModel& cam = rig.input.cameras[0].model;
  const LutView& pro = rig.input.projector;
  size_t checked = 0;
  for (int y = 0; y < 120; y += 3) {
    for (int x = 0; x < 160; x += 3) {
      auto s = lut.camera(0, x, y);
      if (!s) continue;
      ++checked;
      const Eigen::Vector3d ray = *cam.unproject({x, y});
      EXPECT_LT(s->gfx3.cast<double>().normalized().cross(ray).norm(), 1e-5) << x << "," << y;
      const Eigen::Vector2d expected = *pro.model.project(pro.from_gfx3 * s->gfx3.cast<double>());
      EXPECT_LT((expected - s->pro2.cast<double>()).norm(), 0.02) << x << "," << y;  // 1/64 px steps
      EXPECT_NEAR(s->confidence, std::abs(s->normal.dot(ray.cast<float>())), 1e-3);
      EXPECT_NEAR(s->normal.norm(), 1.0f, 1e-4f);
      EXPECT_EQ(s->region, 0);
    }
  }
  EXPECT_GT(checked, 500u);
  EXPECT_EQ(lut.camera_entries(0), [&] {
    size_t n = 0;
    for (int y = 0; y < 120; ++y) for (int x = 0; x < 160; ++x) n += lut.camera(0, x, y) ? 1 : 0;
    return n;
  }());
}

TEST(BuildLookupTable, ProjectorEntriesNameTheCamerasThatSeeThePoint) {
  const Rig rig;
  const LookupTable lut = built(rig);
  int seen_by_both = 0, seen_by_cam0_only = 0, empty = 0;
  for (int y = 0; y < 180; y += 2) {
    for (int x = 0; x < 320; x += 2) {
      auto s = lut.projector(x, y);
      if (!s) {
        ++empty;
        continue;
      }
      for (int c = 0; c < 2; ++c) {
        const LutView& v = rig.input.cameras[static_cast<size_t>(c)];
        auto px = v.model.project(v.from_gfx3 * s->gfx3.cast<double>());
        const bool in_view = px && v.model.contains(*px);
        ASSERT_EQ(s->cam2[static_cast<size_t>(c)].has_value(), in_view) << "camera " << c << " at " << x << "," << y;
        if (in_view) {
          EXPECT_LT((*px - s->cam2[static_cast<size_t>(c)]->cast<double>()).norm(), 0.03);
        }
      }
      EXPECT_FALSE(s->cam2[2].has_value());  // no third camera
      if (s->cam2[0] && s->cam2[1]) ++seen_by_both;
      if (s->cam2[0] && !s->cam2[1]) ++seen_by_cam0_only;
    }
  }
  EXPECT_GT(seen_by_both, 100);
  EXPECT_GT(seen_by_cam0_only, 100);  // cam1's cells are empty where it cannot see
  EXPECT_GT(empty, 100);              // the projector's corners miss the dome
}

TEST(BuildLookupTable, SubPixelQueriesInterpolateBetweenNeighbours) {
  const Rig rig;
  const LookupTable lut = built(rig);
  const auto a = lut.projector(160, 90), b = lut.projector(161, 90), c = lut.projector(160, 91), d = lut.projector(161, 91);
  ASSERT_TRUE(a && b && c && d);
  const auto mid = lut.projector_at({160.5, 90.5});
  ASSERT_TRUE(mid);
  EXPECT_LT((mid->gfx3 - (a->gfx3 + b->gfx3 + c->gfx3 + d->gfx3) / 4).norm(), 1e-4f);
  ASSERT_TRUE(mid->cam2[0]);
  EXPECT_LT((*mid->cam2[0] - (*a->cam2[0] + *b->cam2[0] + *c->cam2[0] + *d->cam2[0]) / 4).norm(), 1e-4f);
  const auto quarter = lut.camera_at(0, {80.25, 60.0});
  const auto c0 = lut.camera(0, 80, 60), c1 = lut.camera(0, 81, 60);
  ASSERT_TRUE(quarter && c0 && c1);
  EXPECT_LT((quarter->pro2 - (0.75f * c0->pro2 + 0.25f * c1->pro2)).norm(), 1e-3f);
  EXPECT_FALSE(lut.projector_at({-5.0, 3.0}));
  EXPECT_FALSE(lut.camera_at(0, {std::nan(""), 3.0}));
  EXPECT_FALSE(lut.camera(5, 1, 1));
}

TEST(BuildLookupTable, NearestFindsTheProjectorPixelOfAPointNearTheSurface) {
  const Rig rig;
  const LookupTable lut = built(rig);
  for (const Eigen::Vector2i& pixel : {Eigen::Vector2i(160, 90), Eigen::Vector2i(120, 60), Eigen::Vector2i(200, 130)}) {
    const auto s = lut.projector(pixel.x(), pixel.y());
    ASSERT_TRUE(s);
    const Eigen::Vector3f off_surface = s->gfx3 + 0.2f * s->normal;
    const auto found = lut.nearest(off_surface, 3.0f);
    ASSERT_TRUE(found);
    EXPECT_LE((found->pro2 - pixel).cwiseAbs().maxCoeff(), 1);
    EXPECT_NEAR(found->distance_mm, 0.2f, 0.1f);
  }
  EXPECT_FALSE(lut.nearest({0, 0, 100}, 3.0f));  // nowhere near the surface
}

TEST(BuildLookupTable, RefusesBadInput) {
  Rig rig;
  rig.input.surface = nullptr;
  EXPECT_FALSE(build_lookup_table(rig.input, {}));
  Rig too_many;
  for (int i = 0; i < 8; ++i) too_many.input.cameras.push_back(too_many.input.cameras[0]);
  auto r = build_lookup_table(too_many.input, {});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("1 to 8"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace touchshell::calib
