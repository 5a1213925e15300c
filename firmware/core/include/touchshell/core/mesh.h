#pragma once
// Triangle meshes with per-vertex normals, in millimetres once placed in a rig.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <vector>

#include "touchshell/core/result.h"
#include "touchshell/core/rigid_transform.h"

namespace touchshell {

using Triangle = std::array<uint32_t, 3>;  // counter-clockwise seen from the normal's side

struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3f> normals;  // per vertex, unit length; empty until computed
  std::vector<Triangle> triangles;
};

// Area-weighted vertex normals from the triangles' winding. Vertices used by no triangle,
// or only by degenerate ones, get a zero normal.
std::vector<Eigen::Vector3f> vertex_normals(const std::vector<Eigen::Vector3f>& positions,
                                            const std::vector<Triangle>& triangles);

// Every index in range and every normal present (if any) finite; the error names the first
// bad triangle or vertex.
Status validate_mesh(const TriangleMesh& mesh);

Eigen::AlignedBox3f bounding_box(const TriangleMesh& mesh);

// Drops the vertices no triangle uses (after cutting triangles away), keeping the order of
// the rest and renumbering the triangles.
TriangleMesh without_unused_vertices(const TriangleMesh& mesh);

// x_out = world_from_mesh * (scale * x). Normals are rotated (and flipped when scale < 0,
// which also reverses the winding so that it keeps agreeing with the normals).
TriangleMesh transformed(const TriangleMesh& mesh, double scale, const Rigid3d& world_from_mesh);

// Loop subdivision, `levels` times: each triangle becomes four and every vertex moves toward
// the smooth limit surface (Loop 1987; Warren's weights). Edges used by one triangle, or by
// three or more, are kept as creases: they are smoothed only along themselves (a cubic
// B-spline of the old rim), so a shell's open rim stays a rim. Normals are recomputed. Each
// level multiplies the triangles by four.
TriangleMesh loop_subdivided(const TriangleMesh& mesh, int levels);

// How consistently the triangles are wound: an interior edge shared by two triangles should
// be walked once in each direction.
struct OrientationReport {
  size_t consistent_edges = 0;    // shared by two triangles, walked in opposite directions
  size_t inconsistent_edges = 0;  // shared by two triangles, walked the same way
  size_t boundary_edges = 0;      // used by one triangle
  size_t non_manifold_edges = 0;  // used by three or more
};
OrientationReport check_orientation(const TriangleMesh& mesh);

}  // namespace touchshell
