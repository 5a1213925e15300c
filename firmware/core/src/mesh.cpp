#include "touchshell/core/mesh.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <unordered_map>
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

namespace {

uint64_t edge_key(uint32_t a, uint32_t b) {
  return (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
}

// Written here rather than taken from a library: of Debian's, only CGAL and OpenSubdiv do
// it, each a large dependency for one small function.
TriangleMesh loop_once(const TriangleMesh& mesh) {
  struct Edge {
    uint32_t a, b;
    std::vector<uint32_t> opposite;  // the third vertex of each triangle on the edge
    uint32_t midpoint = 0;
  };
  std::unordered_map<uint64_t, Edge> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = t[k], b = t[(k + 1) % 3], c = t[(k + 2) % 3];
      auto [it, inserted] = edges.try_emplace(edge_key(a, b), Edge{std::min(a, b), std::max(a, b), {}, 0});
      it->second.opposite.push_back(c);
    }
  }
  const auto& p = mesh.positions;
  const size_t n = p.size();
  // Per old vertex: its neighbours over smooth edges and over crease edges.
  std::vector<std::vector<uint32_t>> smooth(n), crease(n);
  for (const auto& [key, e] : edges) {
    auto& list = e.opposite.size() == 2 ? smooth : crease;
    list[e.a].push_back(e.b);
    list[e.b].push_back(e.a);
  }
  TriangleMesh out;
  out.positions.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const Eigen::Vector3f& x = p[v];
    if (crease[v].size() == 2) {  // on a rim or crease line: the curve's B-spline rule
      out.positions[v] = 0.75f * x + 0.125f * (p[crease[v][0]] + p[crease[v][1]]);
    } else if (!crease[v].empty()) {  // a corner where creases meet: stays
      out.positions[v] = x;
    } else if (!smooth[v].empty()) {
      const auto k = static_cast<float>(smooth[v].size());
      const float beta = smooth[v].size() == 3 ? 3.0f / 16 : 3.0f / (8 * k);
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      for (uint32_t w : smooth[v]) sum += p[w];
      out.positions[v] = (1 - k * beta) * x + beta * sum;
    } else {
      out.positions[v] = x;  // used by no triangle
    }
  }
  for (auto& [key, e] : edges) {
    e.midpoint = static_cast<uint32_t>(out.positions.size());
    if (e.opposite.size() == 2) {
      out.positions.push_back(0.375f * (p[e.a] + p[e.b]) + 0.125f * (p[e.opposite[0]] + p[e.opposite[1]]));
    } else {
      out.positions.push_back(0.5f * (p[e.a] + p[e.b]));
    }
  }
  out.triangles.reserve(mesh.triangles.size() * 4);
  for (const Triangle& t : mesh.triangles) {
    const uint32_t m01 = edges.at(edge_key(t[0], t[1])).midpoint, m12 = edges.at(edge_key(t[1], t[2])).midpoint,
                   m20 = edges.at(edge_key(t[2], t[0])).midpoint;
    out.triangles.push_back({t[0], m01, m20});
    out.triangles.push_back({t[1], m12, m01});
    out.triangles.push_back({t[2], m20, m12});
    out.triangles.push_back({m01, m12, m20});
  }
  return out;
}

}  // namespace

TriangleMesh loop_subdivided(const TriangleMesh& mesh, int levels) {
  TriangleMesh out = mesh;
  for (int i = 0; i < levels; ++i) out = loop_once(out);
  out.normals = vertex_normals(out.positions, out.triangles);
  return out;
}

}  // namespace touchshell
