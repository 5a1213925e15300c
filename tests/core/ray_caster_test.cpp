#include "touchshell/core/ray_caster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "test_support.h"
#include "touchshell/core/mesh_io.h"

namespace touchshell {
namespace {

struct BruteHit {
  bool hit = false;
  double distance = std::numeric_limits<double>::infinity();
  uint32_t triangle = 0;
  double u = 0, v = 0;
};

// Möller–Trumbore over every triangle, in double precision: the reference.
BruteHit brute_force(const TriangleMesh& mesh, const Ray& ray) {
  BruteHit best;
  const Eigen::Vector3d o = ray.origin.cast<double>(), d = ray.direction.cast<double>();
  for (uint32_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    const Eigen::Vector3d p0 = mesh.positions[t[0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.positions[t[1]].cast<double>() - p0;
    const Eigen::Vector3d e2 = mesh.positions[t[2]].cast<double>() - p0;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-300) continue;
    const Eigen::Vector3d s = o - p0;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    const double dist = e2.dot(q) / det;
    if (dist >= ray.t_min && dist <= ray.t_max && dist < best.distance) best = {true, dist, i, u, v};
  }
  return best;
}

TriangleMesh uv_sphere(int rings, int segments, float radius) {
  TriangleMesh m;
  for (int r = 0; r <= rings; ++r) {
    const double theta = M_PI * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * M_PI * s / segments;
      m.positions.emplace_back(radius * std::sin(theta) * std::cos(phi),
                               radius * std::sin(theta) * std::sin(phi), radius * std::cos(theta));
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = r * segments + s, b = r * segments + (s + 1) % segments;
      const uint32_t c = a + segments, d = b + segments;
      if (r > 0) m.triangles.push_back({a, c, b});
      if (r + 1 < rings) m.triangles.push_back({b, c, d});
    }
  }
  m.normals = vertex_normals(m.positions, m.triangles);
  return m;
}

// Rays from outside the mesh's box: half aimed at a random point well inside a random
// triangle (so a hit is expected, perhaps on an occluder), half in random directions.
std::vector<Ray> random_rays(const TriangleMesh& mesh, size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  const auto box = bounding_box(mesh);
  const float extent = box.sizes().norm();
  std::normal_distribution<float> gauss(0, 1);
  std::uniform_real_distribution<float> unit(0, 1);
  std::uniform_int_distribution<size_t> pick(0, mesh.triangles.size() - 1);
  std::vector<Ray> rays;
  for (size_t i = 0; i < count; ++i) {
    const Eigen::Vector3f dir(gauss(rng), gauss(rng), gauss(rng));
    Ray ray;
    ray.origin = box.center() + dir.normalized() * extent;
    if (i % 2 == 0) {
      const auto& t = mesh.triangles[pick(rng)];
      // Uniform in the triangle, then shrunk toward its centroid: at least 1/30 from an
      // edge in barycentric terms, so that no ray is aimed at an edge Embree and the
      // reference could assign to different neighbours.
      float a = unit(rng), b = unit(rng);
      if (a + b > 1) { a = 1 - a; b = 1 - b; }
      a = 1.0f / 3 + 0.9f * (a - 1.0f / 3);
      b = 1.0f / 3 + 0.9f * (b - 1.0f / 3);
      const Eigen::Vector3f target = (1 - a - b) * mesh.positions[t[0]] + a * mesh.positions[t[1]] +
                                     b * mesh.positions[t[2]];
      ray.direction = (target - ray.origin).normalized();
    } else {
      ray.direction = Eigen::Vector3f(gauss(rng), gauss(rng), gauss(rng)).normalized();
    }
    rays.push_back(ray);
  }
  return rays;
}

void expect_matches_brute_force(const TriangleMesh& mesh, size_t count, uint32_t seed) {
  auto caster = RayCaster::create(mesh);
  ASSERT_TRUE(caster) << caster.error().message;
  const auto rays = random_rays(mesh, count, seed);
  std::vector<RayHit> hits(rays.size());
  caster->cast(rays, hits, {.threads = 2, .coherent = false});
  size_t hit_count = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const BruteHit expected = brute_force(mesh, rays[i]);
    ASSERT_EQ(hits[i].hit, expected.hit) << "ray " << i;
    if (!expected.hit) continue;
    ++hit_count;
    // Embree intersects in float: 1e-4 of the ray length is ~100 float ulps, and far below
    // the 0.1 mm that matters for a shell.
    EXPECT_NEAR(hits[i].distance, expected.distance, 1e-4 * expected.distance) << "ray " << i;
    EXPECT_EQ(hits[i].triangle, expected.triangle) << "ray " << i;
    // The barycentrics, as the point they name on the triangle: the same budget as the
    // distance. (As numbers they are not a fair test: Embree works in float relative to the
    // ray's origin, hundreds of millimetres away, so on Igea's sub-millimetre triangles its
    // barycentrics are off by up to 5e-3 on arm64, whose Embree rounds differently from
    // amd64's, while the point they name is off by 4 microns.)
    const auto& t = mesh.triangles[expected.triangle];
    auto on_triangle = [&](double u, double v) {
      return ((1 - u - v) * mesh.positions[t[0]].cast<double>() + u * mesh.positions[t[1]].cast<double>() +
              v * mesh.positions[t[2]].cast<double>()).eval();
    };
    const Eigen::Vector3d expected_point = on_triangle(expected.u, expected.v);
    const double point_error = (on_triangle(hits[i].barycentric.x(), hits[i].barycentric.y()) - expected_point).norm();
    EXPECT_LT(point_error, 1e-4 * expected.distance) << "ray " << i;
    const Eigen::Vector3f n = ((1 - expected.u - expected.v) * mesh.normals[t[0]].cast<double>() +
                               expected.u * mesh.normals[t[1]].cast<double>() +
                               expected.v * mesh.normals[t[2]].cast<double>()).normalized().cast<float>();
    EXPECT_GT(hits[i].normal.dot(n), 0.999f) << "ray " << i;
    EXPECT_NEAR(hits[i].normal.norm(), 1.0f, 1e-5f);
  }
  EXPECT_GE(hit_count, count / 2);  // the aimed half hits
}

TEST(RayCaster, MatchesBruteForceOnASphere) {
  expect_matches_brute_force(uv_sphere(40, 60, 100.0f), 4000, 1);
}

TEST(RayCaster, MatchesBruteForceOnSuzanne) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "suzanne.obj");
  auto mesh = read_mesh(path);
  ASSERT_TRUE(mesh) << mesh.error().message;
  expect_matches_brute_force(transformed(*mesh, 70.0, Rigid3d()), 4000, 2);
}

TEST(RayCaster, MatchesBruteForceOnIgea) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "igea.obj");
  auto mesh = read_mesh(path);
  ASSERT_TRUE(mesh) << mesh.error().message;
  // Millimetres, as in a rig; 1,000 rays keep the 268k-triangle brute force to seconds.
  expect_matches_brute_force(transformed(*mesh, 2000.0, Rigid3d()), 1000, 3);
}

TEST(RayCaster, BatchesAgreeWithSingleRaysForAnyThreadCount) {
  const TriangleMesh mesh = uv_sphere(20, 30, 50.0f);
  auto caster = RayCaster::create(mesh);
  ASSERT_TRUE(caster);
  const auto rays = random_rays(mesh, 5003, 4);  // not a multiple of the packet size
  for (unsigned threads : {1u, 2u, 3u}) {
    std::vector<RayHit> hits(rays.size());
    caster->cast(rays, hits, {.threads = threads, .coherent = true});
    for (size_t i = 0; i < rays.size(); ++i) {
      const RayHit single = caster->cast(rays[i]);
      ASSERT_EQ(hits[i].hit, single.hit);
      if (single.hit) {
        EXPECT_EQ(hits[i].triangle, single.triangle);
        EXPECT_FLOAT_EQ(hits[i].distance, single.distance);
      }
    }
  }
}

TEST(RayCaster, RespectsTheRaysInterval) {
  const TriangleMesh mesh = uv_sphere(20, 30, 50.0f);
  auto caster = RayCaster::create(mesh);
  ASSERT_TRUE(caster);
  // Off the poles, where the sphere's fans meet in one point.
  Ray ray{{3, 4, -200}, {0, 0, 1}};
  const RayHit front = caster->cast(ray);
  ASSERT_TRUE(front.hit);
  EXPECT_NEAR(front.distance, 150.25f, 0.5f);  // the sphere's facets sit inside its radius
  EXPECT_LT(front.normal.z(), -0.98f);         // facing the ray (true normal: -0.995)
  ray.t_min = 200;
  const RayHit back = caster->cast(ray);
  ASSERT_TRUE(back.hit);
  EXPECT_NEAR(back.distance, 250.0f, 0.5f);
  ray.t_max = 240;
  EXPECT_FALSE(caster->cast(ray).hit);
}

// The reference for the closest point: per triangle, the nearest of the face's plane
// projection (when inside) and the three edges' nearest points, over every triangle.
double brute_force_distance(const TriangleMesh& mesh, const Eigen::Vector3d& p) {
  auto on_segment = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    return (a + t * (b - a) - p).norm();
  };
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>(), b = mesh.positions[t[1]].cast<double>(),
                          c = mesh.positions[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
    const Eigen::Vector3d q = p - n * n.dot(p - a);
    // Inside when q is on the inner side of all three edges.
    const bool inside = (b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
                        (a - c).cross(q - c).dot(n) >= 0;
    if (inside) best = std::min(best, (q - p).norm());
    best = std::min({best, on_segment(a, b), on_segment(b, c), on_segment(c, a)});
  }
  return best;
}

TEST(RayCaster, ClosestPointMatchesBruteForce) {
  TOUCHSHELL_REQUIRE_SHARED_MESH(path, "suzanne.obj");
  auto mesh = read_mesh(path);
  ASSERT_TRUE(mesh) << mesh.error().message;
  mesh->normals = vertex_normals(mesh->positions, mesh->triangles);
  auto caster = RayCaster::create(*mesh);
  ASSERT_TRUE(caster) << caster.error().message;
  std::mt19937 rng(7);
  const auto box = bounding_box(*mesh);
  std::uniform_real_distribution<float> x(box.min().x() - 0.2f, box.max().x() + 0.2f),
      y(box.min().y() - 0.2f, box.max().y() + 0.2f), z(box.min().z() - 0.2f, box.max().z() + 0.2f);
  int found = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3f p(x(rng), y(rng), z(rng));
    const double expected = brute_force_distance(*mesh, p.cast<double>());
    const ClosestPoint c = caster->closest_point(p, 0.3f);
    ASSERT_EQ(c.found, expected < 0.3) << "point " << i << " at " << expected;
    if (!c.found) continue;
    ++found;
    EXPECT_NEAR(c.distance, expected, 1e-5) << "point " << i;
    EXPECT_NEAR((c.point - p).norm(), c.distance, 1e-5) << "point " << i;
  }
  EXPECT_GT(found, 100);  // the radius reaches the surface from many of the samples
}

TEST(RayCaster, RefusesAMeshWithoutNormals) {
  TriangleMesh mesh = uv_sphere(4, 6, 1.0f);
  mesh.normals.clear();
  auto caster = RayCaster::create(mesh);
  ASSERT_FALSE(caster);
  EXPECT_NE(caster.error().message.find("normal"), std::string::npos);
}

}  // namespace
}  // namespace touchshell
