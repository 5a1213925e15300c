#include "touchshell/core/mesh.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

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


// An octahedron inscribed in the unit sphere, wound counter-clockwise seen from outside.
TriangleMesh octahedron() {
  TriangleMesh m;
  m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  m.normals = vertex_normals(m.positions, m.triangles);
  return m;
}

// The angles between the normals of triangles that share an edge, sorted: how creased.
std::vector<double> crease_angles_deg(const TriangleMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<Eigen::Vector3f>> by_edge;
  for (const Triangle& t : m.triangles) {
    const Eigen::Vector3f n =
        (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]).normalized();
    for (int k = 0; k < 3; ++k) by_edge[std::minmax(t[k], t[(k + 1) % 3])].push_back(n);
  }
  std::vector<double> angles;
  for (const auto& [edge, normals] : by_edge) {
    if (normals.size() == 2) {
      angles.push_back(std::acos(std::clamp(static_cast<double>(normals[0].dot(normals[1])), -1.0, 1.0)) * 180 / M_PI);
    }
  }
  std::sort(angles.begin(), angles.end());
  return angles;
}

TEST(LoopSubdivided, SmoothsAClosedMeshAndKeepsItClosed) {
  const TriangleMesh coarse = octahedron();
  const TriangleMesh fine = loop_subdivided(coarse, 3);
  EXPECT_EQ(fine.triangles.size(), coarse.triangles.size() * 64);
  ASSERT_EQ(fine.normals.size(), fine.positions.size());
  const OrientationReport o = check_orientation(fine);
  EXPECT_EQ(o.boundary_edges, 0u);
  EXPECT_EQ(o.inconsistent_edges, 0u);
  EXPECT_EQ(o.non_manifold_edges, 0u);
  // The octahedron's creases (70.5 degrees between face normals) become gentle: away from
  // its six 4-valent vertices each level halves them; near those vertices they shrink
  // more slowly, but shrink.
  const auto before = crease_angles_deg(coarse), after = crease_angles_deg(fine);
  EXPECT_NEAR(before.back(), 70.5, 0.1);
  EXPECT_LT(after[after.size() / 2], 10);
  EXPECT_LT(after.back(), 0.5 * before.back());
  // Loop's scheme is symmetric: the shape stays centred and round (every vertex at about
  // the same distance from the centre), inside the octahedron's vertices.
  double nearest = 1e9, farthest = 0;
  for (const auto& p : fine.positions) {
    nearest = std::min(nearest, static_cast<double>(p.norm()));
    farthest = std::max(farthest, static_cast<double>(p.norm()));
  }
  EXPECT_LT(farthest, 1.0);
  EXPECT_LT(farthest - nearest, 0.2 * farthest);
  for (size_t i = 0; i < fine.positions.size(); ++i) {
    EXPECT_GT(fine.normals[i].dot(fine.positions[i].normalized()), 0.9f) << "vertex " << i << " points inward";
  }
}

TEST(LoopSubdivided, KeepsAFlatSheetFlatAndItsStraightRimStraight) {
  TriangleMesh sheet;  // a 3 x 3 square of quads in z = 0, spanning [0, 3] x [0, 3]
  for (int y = 0; y <= 3; ++y) {
    for (int x = 0; x <= 3; ++x) sheet.positions.emplace_back(x, y, 0);
  }
  for (uint32_t y = 0; y < 3; ++y) {
    for (uint32_t x = 0; x < 3; ++x) {
      const uint32_t a = y * 4 + x;
      sheet.triangles.push_back({a, a + 1, a + 4});
      sheet.triangles.push_back({a + 1, a + 5, a + 4});
    }
  }
  const TriangleMesh fine = loop_subdivided(sheet, 2);
  EXPECT_EQ(fine.triangles.size(), sheet.triangles.size() * 16);
  EXPECT_EQ(check_orientation(fine).boundary_edges, 48u);  // 12 rim edges, each split in 4
  for (const auto& p : fine.positions) {
    EXPECT_FLOAT_EQ(p.z(), 0.0f);
    EXPECT_GE(p.x(), -1e-6f);
    EXPECT_LE(p.x(), 3 + 1e-6f);
  }
  // The rim is a B-spline of the old one: straight where the old rim was straight (the
  // corners round off), so the middle of the bottom edge stays on y = 0.
  for (float x : {1.0f, 1.25f, 1.5f, 1.75f, 2.0f}) {
    const bool found = std::any_of(fine.positions.begin(), fine.positions.end(), [&](const Eigen::Vector3f& p) {
      return std::abs(p.x() - x) < 1e-5f && std::abs(p.y()) < 1e-6f;
    });
    EXPECT_TRUE(found) << "no rim vertex at (" << x << ", 0)";
  }
}

TEST(LoopSubdivided, ZeroLevelsOnlyComputesNormals) {
  TriangleMesh m = octahedron();
  m.normals.clear();
  const TriangleMesh same = loop_subdivided(m, 0);
  EXPECT_EQ(same.positions, m.positions);
  EXPECT_EQ(same.triangles, m.triangles);
  EXPECT_EQ(same.normals.size(), m.positions.size());
}

}  // namespace
}  // namespace touchshell
