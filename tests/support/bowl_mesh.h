#pragma once
// A height field for lookup-table tests: a square sheet across x and y whose middle bulges
// toward the cameras (smaller z), as a face does. Header-only, so that the fuzzer's seed
// program can use it without the test library.
#include <cmath>

#include "touchshell/core/mesh.h"

namespace touchshell::testing {

// n x n quads over [-half, half]^2 mm; z = far_z - bulge * exp(-r^2 / (2 sigma^2)).
inline TriangleMesh bowl_mesh(int n, float half_mm, float far_z_mm, float bulge_mm, float sigma_mm) {
  TriangleMesh m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const float x = -half_mm + 2 * half_mm * static_cast<float>(i) / static_cast<float>(n);
      const float y = -half_mm + 2 * half_mm * static_cast<float>(j) / static_cast<float>(n);
      m.positions.emplace_back(x, y, far_z_mm - bulge_mm * std::exp(-(x * x + y * y) / (2 * sigma_mm * sigma_mm)));
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const auto a = static_cast<uint32_t>(j * (n + 1) + i), b = a + 1, c = a + static_cast<uint32_t>(n) + 1, d = c + 1;
      m.triangles.push_back({a, c, b});
      m.triangles.push_back({b, c, d});
    }
  }
  m.normals = vertex_normals(m.positions, m.triangles);
  return m;
}

}  // namespace touchshell::testing
