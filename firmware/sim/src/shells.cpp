#include "touchshell/sim/shells.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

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

// The z of a face mask's point at (x, y), where `front` (cos lat cos lon) says how far
// toward the ellipsoid's rim it lies. The relief fades toward the rim so that it never
// folds the steep sides over.
double surface_z(double c, const std::vector<Bump>& bumps, double x, double y, double front) {
  return c * front + relief(bumps, x, y) * std::min(1.0, 2.0 * front);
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
      const double z = surface_z(c, bumps, x, y, std::cos(lat) * std::cos(lon));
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

// A face as the shell generator makes it: the ellipsoid's semi-axes, the relief, and where
// the features were put (so that the truth can name them).
struct FaceModel {
  double a = 72, b = 95, c = 92;
  double lat_min_deg = -78, lat_max_deg = 80;
  int lat_steps = 200;
  std::vector<Bump> bumps;
  // Feature centres (x, y) in mm, for the truth.
  double nose_tip_y = 0, upper_lip_y = 0, lower_lip_y = 0, chin_y = 0;
  std::vector<std::pair<std::string, Eigen::Vector2d>> pits;  // canthi and commissures
};

// The surface point in front of (x, y), as relief_mask places it.
Eigen::Vector3d surface_at(const FaceModel& f, double x, double y) {
  const double lat = std::asin(std::clamp(y / f.b, -1.0, 1.0));
  const double lon = std::asin(std::clamp(x / (f.a * std::cos(lat)), -1.0, 1.0));
  return {x, y, surface_z(f.c, f.bumps, x, y, std::cos(lat) * std::cos(lon))};
}

// The y (on the midline) in [from, to] where the surface is furthest forward, searched in
// 0.05 mm steps.
double most_forward_y(const FaceModel& f, double from, double to) {
  double best_y = from, best = -std::numeric_limits<double>::infinity();
  for (double y = from; y <= to; y += 0.05) {
    if (const double z = surface_at(f, 0, y).z(); z > best) best = z, best_y = y;
  }
  return best_y;
}

TriangleMesh face_mask(const FaceModel& f) {
  return relief_mask(f.a, f.b, f.c, 80, f.lat_min_deg, f.lat_max_deg, 160, f.lat_steps, f.bumps);
}

// The y (on the midline) in [from, to] where the surface bends most into a hollow (the
// largest second derivative of z along y, over 1 mm): where a person marks the subnasale and
// the stomion whether or not the profile has a local minimum there.
double hollowest_y(const FaceModel& f, double from, double to) {
  double best_y = from, best = -std::numeric_limits<double>::infinity();
  for (double y = from; y <= to; y += 0.05) {
    const double bend = surface_at(f, 0, y + 1).z() - 2 * surface_at(f, 0, y).z() + surface_at(f, 0, y - 1).z();
    if (bend > best) best = bend, best_y = y;
  }
  return best_y;
}

FaceModel procedural_face(const FaceProportions& p) {
  // Proportions of an adult face: 144 mm wide, 190 mm chin to crown, nose 24 mm proud. At
  // the default proportions the features sit where they always have: the eyes' row at 17 mm,
  // the nose tip at -15, the lips' line at -49.5 and the chin at -78.
  const double l = p.face_length;
  double to_nose = 32 * p.nose_height, to_mouth = 34.5 * p.mouth_height;
  if (const double room = 95 - 22; to_nose + to_mouth > room) {
    const double squeeze = room / (to_nose + to_mouth);
    to_nose *= squeeze, to_mouth *= squeeze;
  }
  FaceModel f;
  f.b = 95 * l;
  const double eyes_y = 17 * l, ex = 32 * p.eye_spacing;
  f.nose_tip_y = eyes_y - to_nose * l;
  const double mouth_y = f.nose_tip_y - to_mouth * l;
  f.upper_lip_y = mouth_y + 5.5 * l, f.lower_lip_y = mouth_y - 5.5 * l;
  f.chin_y = eyes_y - 95 * l;
  const double nose_y = f.nose_tip_y;
  f.bumps = {
      {0, nose_y, 10, 12 * l, 22},                      // nose tip
      {0, eyes_y - 9 * l, 6, 16 * l, 9},                 // nose bridge
      {-9, nose_y - 7 * l, 5, 4 * l, 4},                 // nostril wings
      {9, nose_y - 7 * l, 5, 4 * l, 4},
      {-ex, eyes_y + 1 * l, 14, 9 * l, -9},              // eye sockets
      {ex, eyes_y + 1 * l, 14, 9 * l, -9},
      {-ex, eyes_y, 8, 5 * l, 5},                        // eyes under the lids
      {ex, eyes_y, 8, 5 * l, 5},
      {-(ex - 2), eyes_y + 16 * l, 18, 5 * l, 4},        // brows
      {ex - 2, eyes_y + 16 * l, 18, 5 * l, 4},
      {-(ex + 10), nose_y - 7 * l, 16, 14 * l, 7},       // cheeks
      {ex + 10, nose_y - 7 * l, 16, 14 * l, 7},
      {0, f.upper_lip_y, 16, 4 * l, 6},                  // upper lip
      {0, f.lower_lip_y, 14, 4.5 * l, 6},                // lower lip
      {0, mouth_y, 18, 1.5 * l, -2.5},                   // the line between the lips
      {0, f.chin_y, 14, 9 * l, 6},                       // chin
  };
  f.pits = {{"eye_inner_left", {ex - 13, eyes_y}},  {"eye_inner_right", {-(ex - 13), eyes_y}},
            {"eye_outer_left", {ex + 13, eyes_y}},  {"eye_outer_right", {-(ex + 13), eyes_y}},
            {"mouth_corner_left", {21, mouth_y}},   {"mouth_corner_right", {-21, mouth_y}}};
  for (const auto& [name, xy] : f.pits) f.bumps.push_back({xy.x(), xy.y(), 2.5, 2.5, -2.5});
  return f;
}

FaceModel cartoon_face() {
  FaceModel f;
  f.a = 95, f.b = 100, f.c = 90, f.lat_min_deg = -75, f.lat_steps = 180;
  f.nose_tip_y = -5, f.upper_lip_y = -40, f.lower_lip_y = -60, f.chin_y = -82;
  f.bumps = {
      {0, -5, 18, 18, 32},     // round nose
      {-36, 28, 15, 15, 10},   // bulging eyes
      {36, 28, 15, 15, 10},
      {-34, 46, 16, 4, 5},     // brows
      {34, 46, 16, 4, 5},
      {0, -48, 30, 5, -5},     // wide mouth
      {0, -60, 26, 6, 4},      // lower lip
      {0, -40, 24, 4, 3},      // upper lip
      {0, -82, 16, 7, 4},      // chin
      {-55, -20, 14, 14, 6},   // cheeks
      {55, -20, 14, 14, 6},
  };
  f.pits = {{"eye_inner_left", {20, 28}},  {"eye_inner_right", {-20, 28}},  {"eye_outer_left", {52, 28}},
            {"eye_outer_right", {-52, 28}}, {"mouth_corner_left", {32, -48}}, {"mouth_corner_right", {-32, -48}}};
  for (const auto& [name, xy] : f.pits) f.bumps.push_back({xy.x(), xy.y(), 3, 3, -3});
  return f;
}

std::vector<ShellLandmark> landmarks_of(const FaceModel& f) {
  const double tip = most_forward_y(f, f.nose_tip_y - 8, f.nose_tip_y + 8);
  std::vector<ShellLandmark> out = {
      {"nose_tip", surface_at(f, 0, tip)},
      {"subnasale", surface_at(f, 0, hollowest_y(f, f.upper_lip_y, tip))},
      {"upper_lip", surface_at(f, 0, f.upper_lip_y)},
      {"stomion", surface_at(f, 0, hollowest_y(f, f.lower_lip_y, f.upper_lip_y))},
      {"lower_lip", surface_at(f, 0, f.lower_lip_y)},
      {"chin", surface_at(f, 0, f.chin_y)},
  };
  for (const auto& [name, xy] : f.pits) out.push_back({name, surface_at(f, xy.x(), xy.y())});
  return out;
}

}  // namespace

FaceProportions proportions_of(const SimShellConfig& config) {
  return config.face_seed == 0 ? FaceProportions{} : FaceProportions::varied(static_cast<unsigned>(config.face_seed));
}

FaceProportions FaceProportions::varied(unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> factor(0.8, 1.2);
  FaceProportions p;
  p.face_length = factor(random);
  p.eye_spacing = factor(random);
  p.nose_height = factor(random);
  p.mouth_height = factor(random);
  return p;
}

TriangleMesh procedural_head(const FaceProportions& proportions) { return face_mask(procedural_face(proportions)); }

TriangleMesh cartoon_head() { return face_mask(cartoon_face()); }

std::vector<ShellLandmark> procedural_head_landmarks(const FaceProportions& proportions) {
  return landmarks_of(procedural_face(proportions));
}

std::vector<ShellLandmark> cartoon_head_landmarks() { return landmarks_of(cartoon_face()); }

std::vector<ShellLandmark> shell_landmarks(const SimShellConfig& config) {
  switch (config.kind) {
    case ShellKind::procedural_head: return procedural_head_landmarks(proportions_of(config));
    case ShellKind::cartoon_head: return cartoon_head_landmarks();
    case ShellKind::plane:
    case ShellKind::mesh: break;
  }
  return {};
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
    case ShellKind::procedural_head: return procedural_head(proportions_of(config));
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
