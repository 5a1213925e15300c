// Regions on the face: the layout, how far inside a region a point is, locating GFX3 points on
// the content, and baking regions into a lookup table.
#include "touchshell/patient/regions.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

#include "../render/placed_shell.h"
#include "touchshell/render/content_fit.h"
#include "touchshell/render/head_generator.h"
#include "touchshell/sim/shells.h"

namespace touchshell::patient {
namespace {

TEST(RegionAtFace, NamesThePatientsOwnSides) {
  const render::FaceLayout& L = render::default_face_layout();
  EXPECT_EQ(region_at_face(0, 45), Region::forehead);
  EXPECT_EQ(region_at_face(0, -110), Region::chin);
  EXPECT_EQ(region_at_face(L.eye_x, 0), Region::eye_left);  // +x is the patient's left
  EXPECT_EQ(region_at_face(-L.eye_x, 0), Region::eye_right);
  EXPECT_EQ(region_at_face(55, -40), Region::cheek_left);
  EXPECT_EQ(region_at_face(-55, -40), Region::cheek_right);
  EXPECT_EQ(region_at_face(0, -30), Region::nose);
  EXPECT_EQ(region_at_face(0, L.mouth_y + 5), Region::lip_upper);
  EXPECT_EQ(region_at_face(0, L.mouth_y - 6), Region::lip_lower);
  EXPECT_EQ(region_at_face(140, 120), Region::none);
  EXPECT_EQ(region_side(Region::cheek_left), 1);
  EXPECT_EQ(region_side(Region::eye_right), -1);
  EXPECT_EQ(region_side(Region::nose), 0);
  EXPECT_STREQ(region_name(Region::cheek_left), "left cheek");
  EXPECT_EQ(region_from_id("lip_upper"), Region::lip_upper);
  EXPECT_FALSE(region_from_id("elbow"));
}

TEST(DepthInsideRegion, IsTheDistanceToTheNearestOtherRegion) {
  EXPECT_GE(depth_inside_region(0, 50, 5), 5.0);                // the middle of the forehead
  EXPECT_LE(depth_inside_region(0, 12.5, 5), 1.0);              // at its edge
  const render::FaceLayout& L = render::default_face_layout();
  EXPECT_LT(depth_inside_region(0, L.mouth_y + 0.2, 5), 1.0);  // on the lips' line
}

TEST(FaceLocator, FindsFaceCoordinatesOnTheContent) {
  const render::HeadContent head = render::generate_default_head();
  auto locator = FaceLocator::create(head);
  ASSERT_TRUE(locator) << locator.error().message;
  // Skin vertices: their own face coordinates come back.
  const render::FaceLayout& L = render::default_face_layout();
  const render::ContentPart& skin = head.parts.front();
  ASSERT_EQ(skin.name, "skin");
  int checked = 0;
  for (size_t i = 0; i < skin.positions.size(); i += 997) {
    const Eigen::Vector2d expected(L.x_min + skin.uvs[i].x() * (L.x_max - L.x_min), L.y_max - skin.uvs[i].y() * (L.y_max - L.y_min));
    if (std::abs(expected.y() - L.mouth_y) < 6) continue;  // the closed mouth folds several rows onto one line
    const auto f = locator->face_point(skin.positions[i]);
    ASSERT_TRUE(f);
    EXPECT_LT((*f - expected).norm(), 0.5) << expected.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 20);
  EXPECT_FALSE(locator->face_point(Eigen::Vector3f(0, 0, 500)));  // far off the skin
  EXPECT_EQ(locator->region(Eigen::Vector3f(0, 0, 500)), Region::none);
}

// The default head fitted to procedural heads of varied proportions (true geometry, placed
// as a calibration would see them): the shell's own nose tip is in the nose's region, its lip
// midpoints in the lips', its chin in the chin's. The fit by the nose tip alone, in the same
// run, for comparison: it put the painted mouth under the nose.
TEST(FaceLocator, TheShellsOwnFeaturesAreInTheirRegionsOnVariedHeads) {
  const render::HeadContent head = render::generate_default_head();
  const std::vector<std::pair<std::string, Region>> expected = {
      {"nose_tip", Region::nose}, {"upper_lip", Region::lip_upper}, {"lower_lip", Region::lip_lower}, {"chin", Region::chin}};
  int right = 0, right_by_nose_alone = 0, total = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const sim::FaceProportions proportions = sim::FaceProportions::varied(seed);
    const render::PlacedShell shell = render::placed(sim::procedural_head(proportions));
    const auto truth = sim::procedural_head_landmarks(proportions);
    for (const bool landmarks : {true, false}) {
      render::FitOptions options;
      options.pin_landmarks = landmarks;
      auto fitted = render::fit_to_surface(head, shell.mesh, shell.frame, options);
      ASSERT_TRUE(fitted) << fitted.error().message;
      auto locator = FaceLocator::create(fitted->content);
      ASSERT_TRUE(locator) << locator.error().message;
      for (const auto& [name, region] : expected) {
        const auto t = std::find_if(truth.begin(), truth.end(), [&](const sim::ShellLandmark& l) { return l.name == name; });
        ASSERT_NE(t, truth.end()) << name;
        const Region found = locator->region(shell.to_scan(t->position_mm).cast<float>());
        if (landmarks) {
          EXPECT_EQ(found, region) << "seed " << seed << ": the shell's " << name << " is felt as " << region_name(found);
          right += found == region ? 1 : 0;
          ++total;
        } else {
          right_by_nose_alone += found == region ? 1 : 0;
        }
      }
    }
  }
  std::cout << right << " of " << total << " in their regions with landmarks, " << right_by_nose_alone << " by the nose tip alone\n";
  EXPECT_LT(right_by_nose_alone, right);
}

TEST(WithRegions, SetsEveryEntrysRegionFromItsPointAndKeepsTheRest) {
  const render::HeadContent head = render::generate_default_head();
  auto locator = FaceLocator::create(head);
  ASSERT_TRUE(locator);
  // A small table: projector pixels on the forehead, the left cheek and off the face; a
  // camera pixel looking at each.
  const render::ContentPart& skin = head.parts.front();
  const render::FaceLayout& L = render::default_face_layout();
  const auto skin_point = [&](double x, double y) {
    const Eigen::Vector2f uv(static_cast<float>((x - L.x_min) / (L.x_max - L.x_min)), static_cast<float>((L.y_max - y) / (L.y_max - L.y_min)));
    size_t best = 0;
    for (size_t i = 0; i < skin.uvs.size(); ++i) {
      if ((skin.uvs[i] - uv).squaredNorm() < (skin.uvs[best] - uv).squaredNorm()) best = i;
    }
    return skin.positions[best];
  };
  LutContents c;
  c.cameras = {{8, 8}};
  c.projector = {8, 8};
  c.board_id = "test";
  c.calibration_id = "regions";
  const std::vector<std::pair<Eigen::Vector3f, Region>> points = {
      {skin_point(0, 45), Region::forehead}, {skin_point(55, -40), Region::cheek_left}, {Eigen::Vector3f(0, 0, 600), Region::none}};
  c.camera_samples.emplace_back();
  for (size_t k = 0; k < points.size(); ++k) {
    ProjectorSample p;
    p.gfx3 = points[k].first;
    p.normal = Eigen::Vector3f::UnitZ();
    const auto pixel = static_cast<uint32_t>(2 * k * 8 + 2 * k);  // (2k, 2k): one per 2 x 2 block
    c.projector_samples.emplace_back(pixel, p);
    CameraSample s;
    s.gfx3 = p.gfx3;
    s.normal = p.normal;
    s.confidence = 0.9f;
    s.pro2 = Eigen::Vector2f(static_cast<float>(2 * k), static_cast<float>(2 * k));
    c.camera_samples[0].emplace_back(static_cast<uint32_t>(k), s);
  }
  auto table = LookupTable::assemble(c);
  ASSERT_TRUE(table) << table.error().message;
  auto baked = with_regions(*table, *locator);
  ASSERT_TRUE(baked) << baked.error().message;
  for (size_t k = 0; k < points.size(); ++k) {
    const int at = static_cast<int>(2 * k);
    const auto p = baked->projector(at, at);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->region, static_cast<uint8_t>(points[k].second)) << k;
    EXPECT_TRUE(p->gfx3.isApprox(points[k].first));
    const auto s = baked->camera(0, static_cast<int>(k), 0);
    ASSERT_TRUE(s);
    EXPECT_EQ(s->region, static_cast<uint8_t>(points[k].second)) << k;
    EXPECT_NEAR(s->confidence, 0.9f, 1e-3f);
  }
  EXPECT_EQ(baked->calibration_id(), "regions");
  EXPECT_EQ(count_regions(*baked).projector_pixels[static_cast<size_t>(Region::forehead)], 1u);
}

}  // namespace
}  // namespace touchshell::patient
