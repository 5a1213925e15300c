#include "touchshell/calib/triangulation.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace touchshell::calib {
namespace {

std::optional<Eigen::Vector3d> linear(const std::vector<CameraModel>& models, const std::vector<Rigid3d>& poses,
                                      const std::vector<PointView>& views) {
  Eigen::MatrixXd a(2 * views.size(), 4);
  for (size_t i = 0; i < views.size(); ++i) {
    auto n = models[views[i].camera].normalized_from_pixel({views[i].pixel.x, views[i].pixel.y});
    if (!n) return std::nullopt;
    const Eigen::Matrix<double, 3, 4> p = poses[views[i].camera].matrix();
    a.row(static_cast<Eigen::Index>(2 * i)) = n->x() * p.row(2) - p.row(0);
    a.row(static_cast<Eigen::Index>(2 * i + 1)) = n->y() * p.row(2) - p.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::Vector4d x = svd.matrixV().col(3);
  if (std::abs(x.w()) < 1e-12) return std::nullopt;
  return Eigen::Vector3d(x.head<3>() / x.w());
}

// Residuals (pixels) of every view; empty if the point is behind a camera.
std::optional<Eigen::VectorXd> residuals(const std::vector<CameraModel>& models, const std::vector<Rigid3d>& poses,
                                         const std::vector<PointView>& views, const Eigen::Vector3d& x) {
  Eigen::VectorXd r(2 * views.size());
  for (size_t i = 0; i < views.size(); ++i) {
    auto p = models[views[i].camera].project(poses[views[i].camera] * x);
    if (!p) return std::nullopt;
    r[static_cast<Eigen::Index>(2 * i)] = p->x() - views[i].pixel.x;
    r[static_cast<Eigen::Index>(2 * i + 1)] = p->y() - views[i].pixel.y;
  }
  return r;
}

}  // namespace

std::optional<TriangulatedPoint> triangulate(const std::vector<CameraModel>& models,
                                             const std::vector<Rigid3d>& camera_from_gfx3,
                                             std::vector<PointView> views, const TriangulationOptions& options) {
  while (views.size() >= 2) {
    auto x = linear(models, camera_from_gfx3, views);
    if (!x) return std::nullopt;
    // Gauss-Newton with a numerical Jacobian: three unknowns, a few views.
    for (int it = 0; it < options.iterations; ++it) {
      auto r = residuals(models, camera_from_gfx3, views, *x);
      if (!r) return std::nullopt;
      Eigen::MatrixXd j(r->size(), 3);
      for (int k = 0; k < 3; ++k) {
        Eigen::Vector3d dx = Eigen::Vector3d::Zero();
        dx[k] = 1e-6 * std::max(1.0, x->norm());
        auto rk = residuals(models, camera_from_gfx3, views, *x + dx);
        if (!rk) return std::nullopt;
        j.col(k) = (*rk - *r) / dx[k];
      }
      const Eigen::Vector3d step = (j.transpose() * j).ldlt().solve(-j.transpose() * *r);
      *x += step;
      if (step.norm() < 1e-9) break;
    }
    auto r = residuals(models, camera_from_gfx3, views, *x);
    if (!r) return std::nullopt;
    size_t worst = 0;
    double worst_px = 0, sum2 = 0;
    for (size_t i = 0; i < views.size(); ++i) {
      const double e = std::hypot((*r)[static_cast<Eigen::Index>(2 * i)], (*r)[static_cast<Eigen::Index>(2 * i + 1)]);
      sum2 += e * e;
      if (e > worst_px) worst_px = e, worst = i;
    }
    if (worst_px <= options.max_reprojection_px) {
      TriangulatedPoint point{*x, std::sqrt(sum2 / static_cast<double>(views.size())), worst_px, {}};
      for (const auto& v : views) point.cameras.push_back(v.camera);
      return point;
    }
    views.erase(views.begin() + static_cast<long>(worst));
  }
  return std::nullopt;
}

}  // namespace touchshell::calib
