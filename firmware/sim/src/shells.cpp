#include "touchshell/sim/shells.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "touchshell/core/mesh_io.h"

namespace touchshell::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Bump {
  double x, y;    // centre, mm
  double sx, sy;  // widths (sigma), mm
  double height;  // mm along +z; negative for hollows
};

double relief(const std::vector<Bump>& bumps, double x, double y) {
  double z = 0;
  for (const Bump& b : bumps) {
    const double dx = (x - b.x) / b.sx, dy = (y - b.y) / b.sy;
    z += b.height * std::exp(-0.5 * (dx * dx + dy * dy));
  }
  return z;
}

// An ellipsoid's front, sampled on a longitude/latitude grid (so that the steep rim gets as
// many triangles as the front), with a relief added along z.
TriangleMesh relief_mask(double a, double b, double c, double lon_max_deg, double lat_min_deg,
                         double lat_max_deg, int lon_steps, int lat_steps,
                         const std::vector<Bump>& bumps) {
  TriangleMesh m;
  for (int j = 0; j <= lat_steps; ++j) {
    const double lat = (lat_min_deg + (lat_max_deg - lat_min_deg) * j / lat_steps) * kDeg;
    for (int i = 0; i <= lon_steps; ++i) {
      const double lon = (-lon_max_deg + 2.0 * lon_max_deg * i / lon_steps) * kDeg;
      const double x = a * std::cos(lat) * std::sin(lon);
      const double y = b * std::sin(lat);
      // The relief fades toward the rim so that it never folds the steep sides over.
      const double front = std::cos(lat) * std::cos(lon);
      const double z = c * front + relief(bumps, x, y) * std::min(1.0, 2.0 * front);
      m.positions.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
    }
  }
  const int row = lon_steps + 1;
  for (int j = 0; j < lat_steps; ++j) {
    for (int i = 0; i < lon_steps; ++i) {
      const auto a0 = static_cast<uint32_t>(j * row + i), a1 = a0 + 1;
      const auto b0 = a0 + static_cast<uint32_t>(row), b1 = b0 + 1;
      // +x along i and +y along j: (a0, a1, b0) faces +z.
      m.triangles.push_back({a0, a1, b0});
      m.triangles.push_back({a1, b1, b0});
    }
  }
  m.normals = vertex_normals(m.positions, m.triangles);
  return m;
}

}  // namespace

TriangleMesh procedural_head() {
  // Proportions of an adult face: 144 mm wide, 190 mm chin to crown, nose 24 mm proud.
  const std::vector<Bump> face = {
      {0, -15, 10, 12, 22},   // nose tip
      {0, 8, 6, 16, 9},       // nose bridge
      {-9, -22, 5, 4, 4},     // nostril wings
      {9, -22, 5, 4, 4},
      {-32, 18, 14, 9, -9},   // eye sockets
      {32, 18, 14, 9, -9},
      {-32, 17, 8, 5, 5},     // eyes under the lids
      {32, 17, 8, 5, 5},
      {-30, 33, 18, 5, 4},    // brows
      {30, 33, 18, 5, 4},
      {-42, -22, 16, 14, 7},  // cheeks
      {42, -22, 16, 14, 7},
      {0, -44, 16, 4, 6},     // upper lip
      {0, -55, 14, 4.5, 6},   // lower lip
      {0, -49.5, 18, 1.5, -2.5},  // the line between the lips
      {0, -78, 14, 9, 6},     // chin
  };
  return relief_mask(72, 95, 92, 80, -78, 80, 160, 200, face);
}

TriangleMesh cartoon_head() {
  const std::vector<Bump> face = {
      {0, -5, 18, 18, 32},     // round nose
      {-36, 28, 15, 15, 10},   // bulging eyes
      {36, 28, 15, 15, 10},
      {-34, 46, 16, 4, 5},     // brows
      {34, 46, 16, 4, 5},
      {0, -48, 30, 5, -5},     // wide mouth
      {0, -60, 26, 6, 4},      // lower lip
      {-55, -20, 14, 14, 6},   // cheeks
      {55, -20, 14, 14, 6},
  };
  return relief_mask(95, 100, 90, 80, -75, 80, 160, 180, face);
}

TriangleMesh plane_shell() {
  TriangleMesh m;
  const int n = 150;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.positions.emplace_back(static_cast<float>(-150.0 + 300.0 * i / n),
                               static_cast<float>(-150.0 + 300.0 * j / n), 80.0f);
    }
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const auto a0 = static_cast<uint32_t>(j * (n + 1) + i), a1 = a0 + 1;
      const auto b0 = a0 + static_cast<uint32_t>(n + 1), b1 = b0 + 1;
      m.triangles.push_back({a0, a1, b0});
      m.triangles.push_back({a1, b1, b0});
    }
  }
  m.normals = vertex_normals(m.positions, m.triangles);
  return m;
}

Result<TriangleMesh> make_shell(const SimShellConfig& config) {
  switch (config.kind) {
    case ShellKind::procedural_head: return procedural_head();
    case ShellKind::cartoon_head: return cartoon_head();
    case ShellKind::plane: return plane_shell();
    case ShellKind::mesh: break;
  }
  auto mesh = read_mesh(config.mesh);
  if (!mesh) return mesh.error();
  const Eigen::Vector3d r = config.rotation_deg * kDeg;
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  TriangleMesh placed = transformed(*mesh, config.scale, Rigid3d(rotation, config.translation_mm));
  if (config.subdivisions > 0) placed = loop_subdivided(placed, config.subdivisions);
  if (std::isfinite(config.cut_z_mm)) {
    std::vector<Triangle> kept;
    for (const Triangle& t : placed.triangles) {
      const float z = (placed.positions[t[0]].z() + placed.positions[t[1]].z() + placed.positions[t[2]].z()) / 3;
      if (z >= config.cut_z_mm) kept.push_back(t);
    }
    if (kept.empty()) {
      return make_error(fmt::format("{}: no triangle lies in front of cut_z_mm = {} after the "
                                    "transform",
                                    config.mesh.string(), config.cut_z_mm));
    }
    placed.triangles = std::move(kept);
    placed = without_unused_vertices(placed);
  }
  placed.normals = vertex_normals(placed.positions, placed.triangles);
  return placed;
}

std::vector<NamedSpot> named_spots(ShellKind kind) {
  switch (kind) {
    case ShellKind::procedural_head:
      return {{"forehead", {0, 55}},       {"nose_tip", {0, -15}},    {"left_cheek", {42, -24}},
              {"right_cheek", {-42, -24}}, {"chin", {0, -80}},        {"upper_lip", {0, -44}},
              {"lower_lip", {0, -56}},     {"left_eye", {32, 17}},    {"right_eye", {-32, 17}},
              {"left_temple", {58, 30}},   {"right_temple", {-58, 30}}};
    case ShellKind::cartoon_head:
      return {{"forehead", {0, 62}},       {"nose_tip", {0, -5}},     {"left_cheek", {55, -20}},
              {"right_cheek", {-55, -20}}, {"chin", {0, -75}},        {"left_eye", {36, 28}},
              {"right_eye", {-36, 28}},    {"lower_lip", {0, -60}}};
    case ShellKind::plane:
      return {{"center", {0, 0}}, {"left", {80, 0}}, {"right", {-80, 0}}, {"top", {0, 80}}, {"bottom", {0, -80}}};
    case ShellKind::mesh:
      return {{"center", {0, 0}}};
  }
  return {};
}

}  // namespace touchshell::sim
