#include "touchshell/calib/surface.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <set>

namespace touchshell::calib {
namespace {

// The working grid. With the two shifts (0, 0) and (1/2, 1/2) the circles interleave into a
// grid of half the pitch where the cells with x + y even are measured and the others are the
// mean of their four measured neighbours (or of the two across, or above and below, where the
// grid or the shell ends); with one shift it is the circle grid itself.
struct Lattice {
  int width = 0, height = 0;
  double step_px = 0;  // projector pixels between neighbours
  cv::Point2d origin;  // PRO2 of cell (0, 0)
  std::vector<std::optional<Eigen::Vector3d>> cells;
  std::vector<int> ids;  // circle ID per cell, -1 for filled-in cells
  bool measured_only_on_even = false;

  std::optional<Eigen::Vector3d>& at(int x, int y) { return cells[static_cast<size_t>(y * width + x)]; }
  const std::optional<Eigen::Vector3d>& at(int x, int y) const { return cells[static_cast<size_t>(y * width + x)]; }
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  bool valid(int x, int y) const { return inside(x, y) && at(x, y).has_value(); }
};

Lattice make_lattice(const CircleGrid& grid, const std::map<int, Eigen::Vector3d>& points) {
  Lattice l;
  const auto& shifts = grid.options().shifts;
  const bool interleaved = shifts.size() == 2 && shifts[0] == cv::Point2d(0, 0) && shifts[1] == cv::Point2d(0.5, 0.5);
  const int scale = interleaved ? 2 : 1;
  l.width = grid.columns() * scale;
  l.height = grid.rows() * scale;
  l.step_px = grid.options().pitch_px / scale;
  l.origin = grid.circles().front().centre;
  l.measured_only_on_even = interleaved;
  l.cells.assign(static_cast<size_t>(l.width * l.height), std::nullopt);
  l.ids.assign(l.cells.size(), -1);
  for (const auto& [id, p] : points) {
    const Circle* c = grid.circle(id);
    if (c == nullptr || (c->shift > 0 && !interleaved)) continue;
    const int x = c->column * scale + c->shift, y = c->row * scale + c->shift;
    l.at(x, y) = p;
    l.ids[static_cast<size_t>(y * l.width + x)] = id;
  }
  return l;
}

// The measured neighbours of a measured cell: the diagonals when interleaved, else the axes.
std::vector<std::pair<int, int>> measured_neighbours(const Lattice& l) {
  if (l.measured_only_on_even) return {{1, 1}, {-1, 1}, {1, -1}, {-1, -1}};
  return {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
}

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

// Keeps the group of linked points that is the shell and drops the others.
void keep_shell_group(Lattice& l, const Eigen::Vector3d& cameras_centre, const SurfaceOptions& options) {
  const auto offsets = measured_neighbours(l);
  std::vector<double> steps;
  for (int y = 0; y < l.height; ++y) {
    for (int x = 0; x < l.width; ++x) {
      if (!l.valid(x, y)) continue;
      for (auto [dx, dy] : offsets) {
        if (l.valid(x + dx, y + dy)) steps.push_back((*l.at(x, y) - *l.at(x + dx, y + dy)).norm());
      }
    }
  }
  if (steps.empty()) return;
  std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
  const double limit = options.max_step_factor * steps[steps.size() / 2];
  std::vector<int> parent(l.cells.size());
  std::iota(parent.begin(), parent.end(), 0);
  for (int y = 0; y < l.height; ++y) {
    for (int x = 0; x < l.width; ++x) {
      if (!l.valid(x, y)) continue;
      for (auto [dx, dy] : offsets) {
        if (l.valid(x + dx, y + dy) && (*l.at(x, y) - *l.at(x + dx, y + dy)).norm() < limit) {
          parent[static_cast<size_t>(find_root(parent, y * l.width + x))] = find_root(parent, (y + dy) * l.width + x + dx);
        }
      }
    }
  }
  std::map<int, std::vector<double>> groups;  // root -> distances to the cameras
  for (int i = 0; i < static_cast<int>(l.cells.size()); ++i) {
    if (l.cells[static_cast<size_t>(i)]) groups[find_root(parent, i)].push_back((*l.cells[static_cast<size_t>(i)] - cameras_centre).norm());
  }
  size_t largest = 0;
  for (const auto& [root, d] : groups) largest = std::max(largest, d.size());
  for (auto& [root, d] : groups) std::sort(d.begin(), d.end());
  auto quantile = [](const std::vector<double>& sorted, double q) {
    return sorted[static_cast<size_t>(q * static_cast<double>(sorted.size() - 1))];
  };
  int chosen = -1;
  double nearest = 1e300;
  for (const auto& [root, d] : groups) {
    if (static_cast<double>(d.size()) < options.min_group_fraction * static_cast<double>(largest)) continue;
    if (quantile(d, 0.5) < nearest) nearest = quantile(d, 0.5), chosen = root;
  }
  if (chosen < 0) return;
  const auto& shell = groups.at(chosen);
  const double deepest = quantile(shell, 0.95) + (quantile(shell, 0.95) - quantile(shell, 0.05)) / 2;
  std::set<int> kept;
  for (const auto& [root, d] : groups) {
    if (root == chosen || (static_cast<int>(d.size()) >= options.min_piece_points && quantile(d, 0.5) <= deepest)) {
      kept.insert(root);
    }
  }
  for (int i = 0; i < static_cast<int>(l.cells.size()); ++i) {
    if (l.cells[static_cast<size_t>(i)] && !kept.count(find_root(parent, i))) {
      l.cells[static_cast<size_t>(i)].reset();
      l.ids[static_cast<size_t>(i)] = -1;
    }
  }
}

void fill_interleaved(Lattice& l) {
  if (!l.measured_only_on_even) return;
  for (int y = 0; y < l.height; ++y) {
    for (int x = 0; x < l.width; ++x) {
      if ((x + y) % 2 == 0) continue;
      const bool across = l.valid(x - 1, y) && l.valid(x + 1, y), down = l.valid(x, y - 1) && l.valid(x, y + 1);
      if (across && down) {
        l.at(x, y) = (*l.at(x - 1, y) + *l.at(x + 1, y) + *l.at(x, y - 1) + *l.at(x, y + 1)) / 4;
      } else if (across) {
        l.at(x, y) = (*l.at(x - 1, y) + *l.at(x + 1, y)) / 2;
      } else if (down) {
        l.at(x, y) = (*l.at(x, y - 1) + *l.at(x, y + 1)) / 2;
      }
    }
  }
}

double catmull_rom(double t, double p0, double p1, double p2, double p3) {
  return 0.5 * (2 * p1 + (-p0 + p2) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t * t + (-p0 + 3 * p1 - 3 * p2 + p3) * t * t * t);
}

Eigen::Vector3d catmull_rom(double t, const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                            const Eigen::Vector3d& p3) {
  return {catmull_rom(t, p0.x(), p1.x(), p2.x(), p3.x()), catmull_rom(t, p0.y(), p1.y(), p2.y(), p3.y()),
          catmull_rom(t, p0.z(), p1.z(), p2.z(), p3.z())};
}

}  // namespace

Status SurfaceOptions::check() const {
  if (!(max_step_factor > 1) || !(min_group_fraction > 0 && min_group_fraction <= 1) || min_piece_points < 1 ||
      !(max_normal_change_deg > 0 && max_normal_change_deg < 180) || subdivisions < 1 || subdivisions > 32) {
    return make_error("surface: options out of range");
  }
  return {};
}

Result<DenseSurface> build_surface(const CircleGrid& grid, const std::map<int, Eigen::Vector3d>& points,
                                   const Eigen::Vector3d& cameras_centre, const SurfaceOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  Lattice l = make_lattice(grid, points);
  keep_shell_group(l, cameras_centre, options);
  fill_interleaved(l);

  // Quads with four corners, and their normals.
  const int qw = l.width - 1, qh = l.height - 1;
  std::vector<std::optional<Eigen::Vector3d>> normals(static_cast<size_t>(std::max(0, qw * qh)));
  auto quad = [&](int x, int y) -> std::optional<Eigen::Vector3d>& { return normals[static_cast<size_t>(y * qw + x)]; };
  for (int y = 0; y < qh; ++y) {
    for (int x = 0; x < qw; ++x) {
      if (l.valid(x, y) && l.valid(x + 1, y) && l.valid(x, y + 1) && l.valid(x + 1, y + 1)) {
        const Eigen::Vector3d n = (*l.at(x + 1, y + 1) - *l.at(x, y)).cross(*l.at(x, y + 1) - *l.at(x + 1, y));
        if (n.norm() > 0) quad(x, y) = n.normalized();
      }
    }
  }
  // A quad whose normal turns sharply from its neighbours' is a bad point, not the shell.
  const double min_cos = std::cos(options.max_normal_change_deg * M_PI / 180);
  std::vector<bool> keep(normals.size(), false);
  for (int y = 0; y < qh; ++y) {
    for (int x = 0; x < qw; ++x) {
      if (!quad(x, y)) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      int count = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx || dy) && x + dx >= 0 && y + dy >= 0 && x + dx < qw && y + dy < qh && quad(x + dx, y + dy)) {
            mean += *quad(x + dx, y + dy);
            ++count;
          }
        }
      }
      keep[static_cast<size_t>(y * qw + x)] = count >= 2 && quad(x, y)->dot(mean.normalized()) >= min_cos;
    }
  }

  // Dense vertices: Catmull-Rom over each kept quad, its 4 x 4 control points completed by
  // reflection where the grid ends.
  DenseSurface out;
  const int s = options.subdivisions;
  const int dw = qw * s + 1, dh = qh * s + 1;
  std::vector<int> index(static_cast<size_t>(std::max(0, dw * dh)), -1);
  auto control = [&](int x, int y, Eigen::Vector3d c[4][4]) {
    for (int r = 0; r < 2; ++r) {
      const int yy = y + r;
      c[r + 1][1] = *l.at(x, yy);
      c[r + 1][2] = *l.at(x + 1, yy);
      c[r + 1][0] = l.valid(x - 1, yy) ? *l.at(x - 1, yy) : Eigen::Vector3d(2 * c[r + 1][1] - c[r + 1][2]);
      c[r + 1][3] = l.valid(x + 2, yy) ? *l.at(x + 2, yy) : Eigen::Vector3d(2 * c[r + 1][2] - c[r + 1][1]);
    }
    for (int col = 0; col < 4; ++col) {
      const int xx = x - 1 + col;
      c[0][col] = l.valid(xx, y - 1) ? *l.at(xx, y - 1) : Eigen::Vector3d(2 * c[1][col] - c[2][col]);
      c[3][col] = l.valid(xx, y + 2) ? *l.at(xx, y + 2) : Eigen::Vector3d(2 * c[2][col] - c[1][col]);
    }
  };
  for (int y = 0; y < qh; ++y) {
    for (int x = 0; x < qw; ++x) {
      if (!keep[static_cast<size_t>(y * qw + x)]) continue;
      ++out.quads;
      Eigen::Vector3d c[4][4];
      control(x, y, c);
      for (int b = 0; b <= s; ++b) {
        for (int a = 0; a <= s; ++a) {
          const size_t k = static_cast<size_t>((y * s + b) * dw + x * s + a);
          if (index[k] >= 0) continue;
          const double u = static_cast<double>(a) / s, v = static_cast<double>(b) / s;
          Eigen::Vector3d rows[4];
          for (int r = 0; r < 4; ++r) rows[r] = catmull_rom(u, c[r][0], c[r][1], c[r][2], c[r][3]);
          const Eigen::Vector3d p = catmull_rom(v, rows[0], rows[1], rows[2], rows[3]);
          index[k] = static_cast<int>(out.mesh.positions.size());
          out.mesh.positions.push_back(p.cast<float>());
          out.pro2.emplace_back(static_cast<float>(l.origin.x + (x + u) * l.step_px),
                                static_cast<float>(l.origin.y + (y + v) * l.step_px));
        }
      }
      for (int b = 0; b < s; ++b) {
        for (int a = 0; a < s; ++a) {
          const auto i00 = static_cast<uint32_t>(index[static_cast<size_t>((y * s + b) * dw + x * s + a)]);
          const auto i10 = static_cast<uint32_t>(index[static_cast<size_t>((y * s + b) * dw + x * s + a + 1)]);
          const auto i01 = static_cast<uint32_t>(index[static_cast<size_t>((y * s + b + 1) * dw + x * s + a)]);
          const auto i11 = static_cast<uint32_t>(index[static_cast<size_t>((y * s + b + 1) * dw + x * s + a + 1)]);
          out.mesh.triangles.push_back({i00, i10, i01});
          out.mesh.triangles.push_back({i10, i11, i01});
        }
      }
      for (int dy = 0; dy <= 1; ++dy) {
        for (int dx = 0; dx <= 1; ++dx) {
          const int id = l.ids[static_cast<size_t>((y + dy) * l.width + x + dx)];
          if (id >= 0) out.reliable_ids.insert(id);
        }
      }
    }
  }
  if (out.mesh.triangles.empty()) {
    return make_error("surface: no quad of four reliable neighbouring circles; nothing to interpolate");
  }
  // Face the normals away from the cameras: the cameras look at the inside of the shell.
  out.mesh.normals = vertex_normals(out.mesh.positions, out.mesh.triangles);
  double facing = 0;
  for (size_t i = 0; i < out.mesh.positions.size(); ++i) {
    facing += out.mesh.normals[i].cast<double>().dot(out.mesh.positions[i].cast<double>() - cameras_centre);
  }
  if (facing < 0) {
    for (Triangle& t : out.mesh.triangles) std::swap(t[1], t[2]);
    out.mesh.normals = vertex_normals(out.mesh.positions, out.mesh.triangles);
  }
  return out;
}

}  // namespace touchshell::calib
