#pragma once
// Ray casting against a triangle mesh with Embree 3.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>

#include "touchshell/core/mesh.h"
#include "touchshell/core/result.h"

namespace touchshell {

struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  Eigen::Vector3f direction = Eigen::Vector3f::UnitZ();  // need not be unit length
  float t_min = 0.0f;
  float t_max = std::numeric_limits<float>::infinity();
};

struct RayHit {
  bool hit = false;  // false: the ray missed, and the other fields are unset
  // Ray parameter of the hit: the point is origin + distance * direction, so this is the
  // distance in mesh units when the direction is unit length.
  float distance = std::numeric_limits<float>::infinity();
  uint32_t triangle = 0;
  // Barycentrics (u, v): point = (1 - u - v) * p0 + u * p1 + v * p2 of the triangle.
  Eigen::Vector2f barycentric = Eigen::Vector2f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // vertex normals interpolated, unit
};

struct ClosestPoint {
  bool found = false;  // false: nothing within the search radius
  float distance = std::numeric_limits<float>::infinity();
  uint32_t triangle = 0;
  Eigen::Vector3f point = Eigen::Vector3f::Zero();  // on the mesh
};

struct CastOptions {
  // Threads that share a batch; 0 means one per hardware thread. The caller's thread is
  // one of them.
  unsigned threads = 1;
  // Rays of a batch come from one camera: Embree can trace them as coherent packets.
  bool coherent = true;
};

// A built Embree scene over a copy of the mesh. Casting is thread-safe (any thread may cast
// at any time after create()); the object is movable, not copyable.
class RayCaster {
 public:
  // The mesh needs vertex normals (see vertex_normals()).
  static Result<RayCaster> create(const TriangleMesh& mesh);

  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;
  ~RayCaster();

  RayHit cast(const Ray& ray) const;
  // hits.size() must equal rays.size().
  void cast(std::span<const Ray> rays, std::span<RayHit> hits, const CastOptions& options = {}) const;

  // The point of the mesh nearest `p`, searched within `max_distance` (Embree's BVH point
  // query, so the cost grows with the triangles near p, not with the mesh).
  ClosestPoint closest_point(const Eigen::Vector3f& p, float max_distance) const;

  size_t triangle_count() const;

 private:
  struct Impl;
  explicit RayCaster(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace touchshell
