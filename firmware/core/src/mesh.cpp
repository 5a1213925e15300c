#include "touchshell/core/mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <utility>

namespace touchshell {

std::vector<Eigen::Vector3f> vertex_normals(const std::vector<Eigen::Vector3f>& positions,
                                            const std::vector<Triangle>& triangles) {
  std::vector<Eigen::Vector3d> sums(positions.size(), Eigen::Vector3d::Zero());
  for (const Triangle& t : triangles) {
    const Eigen::Vector3d a = positions[t[0]].cast<double>();
    const Eigen::Vector3d b = positions[t[1]].cast<double>();
    const Eigen::Vector3d c = positions[t[2]].cast<double>();
    // The cross product's length is twice the area: this is the area weighting.
    const Eigen::Vector3d n = (b - a).cross(c - a);
    for (uint32_t v : t) sums[v] += n;
  }
  std::vector<Eigen::Vector3f> normals(positions.size(), Eigen::Vector3f::Zero());
  for (size_t i = 0; i < sums.size(); ++i) {
    const double length = sums[i].norm();
    if (length > 0.0) normals[i] = (sums[i] / length).cast<float>();
  }
  return normals;
}

Status validate_mesh(const TriangleMesh& mesh) {
  const size_t n = mesh.positions.size();
  for (size_t i = 0; i < n; ++i) {
    if (!mesh.positions[i].allFinite()) {
      return make_error(fmt::format("vertex {} has a non-finite position", i));
    }
  }
  if (!mesh.normals.empty() && mesh.normals.size() != n) {
    return make_error(fmt::format("{} normals for {} vertices", mesh.normals.size(), n));
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (uint32_t v : mesh.triangles[i]) {
      if (v >= n) {
        return make_error(
            fmt::format("triangle {} uses vertex {}, but there are only {}", i, v, n));
      }
    }
  }
  return {};
}

Eigen::AlignedBox3f bounding_box(const TriangleMesh& mesh) {
  Eigen::AlignedBox3f box;
  for (const auto& p : mesh.positions) box.extend(p);
  return box;
}

TriangleMesh without_unused_vertices(const TriangleMesh& mesh) {
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> new_index(mesh.positions.size(), kUnused);
  for (const Triangle& t : mesh.triangles) {
    for (uint32_t v : t) new_index[v] = 0;
  }
  TriangleMesh out;
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    if (new_index[i] == kUnused) continue;
    new_index[i] = static_cast<uint32_t>(out.positions.size());
    out.positions.push_back(mesh.positions[i]);
    if (mesh.normals.size() == mesh.positions.size()) out.normals.push_back(mesh.normals[i]);
  }
  out.triangles.reserve(mesh.triangles.size());
  for (const Triangle& t : mesh.triangles) {
    out.triangles.push_back({new_index[t[0]], new_index[t[1]], new_index[t[2]]});
  }
  return out;
}

TriangleMesh transformed(const TriangleMesh& mesh, double scale, const Rigid3d& world_from_mesh) {
  TriangleMesh out;
  out.positions.reserve(mesh.positions.size());
  for (const auto& p : mesh.positions) {
    out.positions.push_back((world_from_mesh * (scale * p.cast<double>())).cast<float>());
  }
  const Eigen::Matrix3f r = world_from_mesh.rotation_matrix().cast<float>();
  const float sign = scale < 0 ? -1.0f : 1.0f;
  out.normals.reserve(mesh.normals.size());
  for (const auto& n : mesh.normals) out.normals.push_back(sign * (r * n));
  out.triangles = mesh.triangles;
  if (scale < 0) {
    // A negative scale mirrors the mesh, which turns the winding inside out.
    for (Triangle& t : out.triangles) std::swap(t[1], t[2]);
  }
  return out;
}

OrientationReport check_orientation(const TriangleMesh& mesh) {
  // Each directed edge (a, b) as a 64-bit key; sorting groups the uses of each undirected
  // edge, and the direction bit says which way each use walks it.
  struct Use {
    uint64_t undirected;
    bool forward;
  };
  std::vector<Use> uses;
  uses.reserve(mesh.triangles.size() * 3);
  for (const Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3];
      const uint32_t lo = std::min(a, b), hi = std::max(a, b);
      uses.push_back({(uint64_t{lo} << 32) | hi, a < b});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const Use& x, const Use& y) {
    return x.undirected < y.undirected;
  });
  OrientationReport report;
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].undirected == uses[i].undirected) ++j;
    const size_t count = j - i;
    if (count == 1) {
      ++report.boundary_edges;
    } else if (count == 2) {
      ++(uses[i].forward != uses[i + 1].forward ? report.consistent_edges
                                                 : report.inconsistent_edges);
    } else {
      ++report.non_manifold_edges;
    }
    i = j;
  }
  return report;
}

}  // namespace touchshell
