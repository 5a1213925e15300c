#include "touchshell/sim/shells.h"

#include <gtest/gtest.h>

#include "test_support.h"
#include "touchshell/core/ray_caster.h"

namespace touchshell::sim {
namespace {

TEST(ProceduralHead, IsLifeSizeWithANoseAndConsistentWinding) {
  const TriangleMesh head = procedural_head();
  ASSERT_TRUE(validate_mesh(head));
  const auto box = bounding_box(head);
  // "About 190 mm from chin to crown"; an adult face is about 140 mm wide.
  EXPECT_NEAR(box.sizes().y(), 190.0f, 10.0f);
  EXPECT_NEAR(box.sizes().x(), 144.0f, 10.0f);
  const auto orientation = check_orientation(head);
  EXPECT_EQ(orientation.inconsistent_edges, 0u);
  EXPECT_EQ(orientation.non_manifold_edges, 0u);
  // The nose tip is the frontmost point, about 20 mm proud of the cheeks.
  auto caster = RayCaster::create(head);
  ASSERT_TRUE(caster);
  auto front_z = [&](float x, float y) {
    const RayHit hit = caster->cast(Ray{{x, y, 500}, {0, 0, -1}});
    EXPECT_TRUE(hit.hit) << x << "," << y;
    return 500 - hit.distance;
  };
  EXPECT_GT(front_z(0, -15) - front_z(42, -24), 12.0f);
  EXPECT_LT(front_z(32, 18), front_z(30, 33));  // the eye sits deeper than the brow
  // Normals point out of the face (+z) at the nose tip.
  const RayHit tip = caster->cast(Ray{{0, -15, 500}, {0, 0, -1}});
  EXPECT_GT(tip.normal.z(), 0.9f);
}

TEST(ProceduralHead, HasRegionsNearlyParallelToTheProjectorAxis) {
  // The rim and the sides of the nose: normals almost perpendicular to z, as the paper's nose.
  const TriangleMesh head = procedural_head();
  size_t grazing = 0;
  for (const auto& n : head.normals) grazing += std::abs(n.z()) < 0.2f ? 1 : 0;
  EXPECT_GT(grazing, head.normals.size() / 20);
}

TEST(ProceduralHead, ProportionsBySeedMoveTheFeaturesAndTheirTruthWithThem) {
  const FaceProportions p = FaceProportions::varied(3);
  for (double f : {p.face_length, p.eye_spacing, p.nose_height, p.mouth_height}) {
    EXPECT_GE(f, 0.8);
    EXPECT_LE(f, 1.2);
  }
  const FaceProportions again = FaceProportions::varied(3), other = FaceProportions::varied(4);
  EXPECT_EQ(again.face_length, p.face_length);  // the same seed, the same face
  EXPECT_NE(other.face_length, p.face_length);
  const TriangleMesh head = procedural_head(p);
  ASSERT_TRUE(validate_mesh(head));
  EXPECT_EQ(check_orientation(head).inconsistent_edges, 0u);
  // Every true landmark lies on the shell, and the eye corners sit in their pits: deeper than
  // the surface 4 mm either side along the eyes' row.
  auto caster = RayCaster::create(head);
  ASSERT_TRUE(caster);
  const auto front_z = [&](double x, double y) {
    const RayHit hit = caster->cast(Ray{{static_cast<float>(x), static_cast<float>(y), 500}, {0, 0, -1}});
    EXPECT_TRUE(hit.hit) << x << "," << y;
    return 500.0 - hit.distance;
  };
  const auto truth = procedural_head_landmarks(p);
  EXPECT_EQ(truth.size(), 12u);
  for (const ShellLandmark& l : truth) {
    EXPECT_NEAR(front_z(l.position_mm.x(), l.position_mm.y()), l.position_mm.z(), 0.3) << l.name;
    if (l.name.starts_with("eye_") || l.name.starts_with("mouth_corner")) {
      const double x = l.position_mm.x(), y = l.position_mm.y();
      EXPECT_LT(l.position_mm.z(), 0.5 * (front_z(x - 4, y) + front_z(x + 4, y))) << l.name;
    }
  }
  // A board's face_seed is the same face.
  SimShellConfig config;
  config.face_seed = 3;
  auto from_board = make_shell(config);
  ASSERT_TRUE(from_board);
  EXPECT_EQ(from_board->positions.size(), head.positions.size());
  EXPECT_EQ(from_board->positions[1000], head.positions[1000]);
  EXPECT_EQ(shell_landmarks(config).front().position_mm, truth.front().position_mm);
}

TEST(Shells, CartoonAndPlaneAreValid) {
  for (const TriangleMesh& m : {cartoon_head(), plane_shell()}) {
    ASSERT_TRUE(validate_mesh(m));
    EXPECT_EQ(check_orientation(m).inconsistent_edges, 0u);
    for (const auto& n : m.normals) EXPECT_GT(n.z(), -0.2f);  // facing +z, away from the rig
  }
}

TEST(MakeShell, PlacesAMeshAndCutsItOpen) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "igea.obj");
  SimShellConfig config;
  config.kind = ShellKind::mesh;
  config.mesh = path;
  config.scale = 2000;
  config.translation_mm = {0, 0, 0};
  config.cut_z_mm = 0;
  auto shell = make_shell(config);
  ASSERT_TRUE(shell) << shell.error().message;
  const auto box = bounding_box(*shell);
  EXPECT_NEAR(box.sizes().y(), 2000 * 0.0993f, 5.0f);  // igea is 0.0993 units tall
  EXPECT_GE(box.min().z(), -10.0f);  // the back of the head is cut away
  EXPECT_LT(shell->triangles.size(), 268686u);
  EXPECT_GT(check_orientation(*shell).boundary_edges, 0u);  // open now

  config.cut_z_mm = 1e4;
  auto none = make_shell(config);
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no triangle lies in front of cut_z_mm"), std::string::npos);
}

}  // namespace
}  // namespace touchshell::sim
