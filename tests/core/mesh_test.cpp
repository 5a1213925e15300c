#include "touchshell/core/mesh.h"

#include <gtest/gtest.h>

namespace touchshell {
namespace {

// A unit cube with every face wound counter-clockwise seen from outside.
TriangleMesh cube() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.positions.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  m.normals = vertex_normals(m.positions, m.triangles);
  return m;
}

TEST(VertexNormals, PointOutOfAClosedMeshWoundCounterClockwise) {
  const TriangleMesh m = cube();
  const Eigen::Vector3f centre(0.5f, 0.5f, 0.5f);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    EXPECT_NEAR(m.normals[i].norm(), 1.0f, 1e-6f);
    EXPECT_GT(m.normals[i].dot(m.positions[i] - centre), 0.0f) << "vertex " << i;
  }
}

TEST(VertexNormals, UnusedVertexGetsZeroNormal) {
  TriangleMesh m = cube();
  m.positions.emplace_back(5, 5, 5);
  const auto normals = vertex_normals(m.positions, m.triangles);
  EXPECT_EQ(normals.back(), Eigen::Vector3f::Zero());
}

TEST(ValidateMesh, NamesAnOutOfRangeIndex) {
  TriangleMesh m = cube();
  m.triangles.push_back({0, 1, 99});
  auto status = validate_mesh(m);
  ASSERT_FALSE(status);
  EXPECT_NE(status.error().message.find("triangle 12 uses vertex 99"), std::string::npos);
}

TEST(CheckOrientation, ClosedCubeIsConsistentWithoutBoundary) {
  const auto report = check_orientation(cube());
  EXPECT_EQ(report.consistent_edges, 18u);
  EXPECT_EQ(report.inconsistent_edges, 0u);
  EXPECT_EQ(report.boundary_edges, 0u);
  EXPECT_EQ(report.non_manifold_edges, 0u);
}

TEST(CheckOrientation, FindsAFlippedTriangle) {
  TriangleMesh m = cube();
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  EXPECT_EQ(check_orientation(m).inconsistent_edges, 3u);
}

TEST(WithoutUnusedVertices, RenumbersAndKeepsTheRest) {
  TriangleMesh m = cube();
  m.triangles.resize(2);  // the bottom face: vertices 0 to 3
  m.positions.insert(m.positions.begin(), Eigen::Vector3f(9, 9, 9));  // unused, first
  for (auto& t : m.triangles) for (auto& v : t) ++v;
  m.normals = vertex_normals(m.positions, m.triangles);
  const TriangleMesh compact = without_unused_vertices(m);
  ASSERT_EQ(compact.positions.size(), 4u);
  EXPECT_EQ(compact.normals.size(), 4u);
  EXPECT_EQ(compact.positions[0], Eigen::Vector3f(0, 0, 0));
  EXPECT_EQ(compact.triangles[0], (Triangle{0, 2, 1}));
  EXPECT_TRUE(validate_mesh(compact));
}

TEST(Transformed, ScalesRotatesAndTranslates) {
  const TriangleMesh m = cube();
  const Rigid3d world_from_mesh(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())), Eigen::Vector3d(0, 0, 100));
  const TriangleMesh t = transformed(m, 200.0, world_from_mesh);
  const auto box = bounding_box(t);
  EXPECT_NEAR(box.sizes().x(), 200.0f, 1e-3f);
  EXPECT_NEAR(box.min().z(), 100.0f - 200.0f, 1e-3f);  // x -> -z under the rotation
  // Transformed normals equal normals recomputed from the transformed triangles.
  const auto recomputed = vertex_normals(t.positions, t.triangles);
  for (size_t i = 0; i < t.normals.size(); ++i) EXPECT_GT(t.normals[i].dot(recomputed[i]), 0.9999f);
}

TEST(Transformed, NegativeScaleKeepsNormalsAndWindingInAgreement) {
  const TriangleMesh t = transformed(cube(), -1.0, Rigid3d());
  const auto recomputed = vertex_normals(t.positions, t.triangles);
  for (size_t i = 0; i < t.normals.size(); ++i) EXPECT_GT(t.normals[i].dot(recomputed[i]), 0.9999f);
  EXPECT_EQ(check_orientation(t).inconsistent_edges, 0u);
}

}  // namespace
}  // namespace touchshell
