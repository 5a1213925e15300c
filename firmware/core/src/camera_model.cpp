#include "touchshell/core/camera_model.h"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <vector>

namespace touchshell {
namespace {

// 1 + 3 k1 s + 5 k2 s^2 + 7 k3 s^3: proportional to d r_distorted / d r at s = r^2.
double radial_slope(const Distortion& d, double s) {
  return 1.0 + s * (3.0 * d.k1 + s * (5.0 * d.k2 + s * 7.0 * d.k3));
}

// Bisection for the sign change of radial_slope in [lo, hi], slope(lo) > 0 >= slope(hi).
double bisect_slope_root(const Distortion& d, double lo, double hi) {
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    double mid = 0.5 * (lo + hi);
    (radial_slope(d, mid) > 0 ? lo : hi) = mid;
  }
  return lo;
}

struct LensValue {
  Eigen::Vector2d distorted;
  Eigen::Matrix2d jacobian;  // d distorted / d normalized
};

LensValue apply_lens(const Distortion& d, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  // d radial / d (r^2)
  const double dradial = d.k1 + r2 * (2.0 * d.k2 + r2 * 3.0 * d.k3);
  LensValue out;
  out.distorted = {x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x),
                   y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y};
  out.jacobian(0, 0) = radial + 2.0 * x * x * dradial + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
  out.jacobian(0, 1) = 2.0 * x * y * dradial + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  out.jacobian(1, 0) = 2.0 * x * y * dradial + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  out.jacobian(1, 1) = radial + 2.0 * y * y * dradial + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  return out;
}

}  // namespace

double max_monotonic_radius_squared(const Distortion& d) {
  // The slope is a cubic in s with slope(0) = 1. It is monotonic between its critical
  // points (roots of 3 k1 + 10 k2 s + 21 k3 s^2), so a sign change, if any, lies in the
  // first interval between consecutive breakpoints whose right end is not positive.
  std::vector<double> breakpoints;
  const double a = 21.0 * d.k3, b = 10.0 * d.k2, c = 3.0 * d.k1;
  if (a != 0.0) {
    const double disc = b * b - 4.0 * a * c;
    if (disc >= 0.0) {
      const double root = std::sqrt(disc);
      for (double s : {(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)}) {
        if (s > 0.0) breakpoints.push_back(s);
      }
    }
  } else if (b != 0.0 && -c / b > 0.0) {
    breakpoints.push_back(-c / b);
  }
  std::sort(breakpoints.begin(), breakpoints.end());
  double lo = 0.0;
  for (double s : breakpoints) {
    if (radial_slope(d, s) <= 0.0) return bisect_slope_root(d, lo, s);
    lo = s;
  }
  // Beyond the last breakpoint the slope is monotonic; it turns negative only if its
  // leading coefficient is negative. Find a bracket by doubling.
  double hi = std::max(1.0, 2.0 * lo);
  for (int i = 0; i < 64; ++i, hi *= 2.0) {
    if (radial_slope(d, hi) <= 0.0) return bisect_slope_root(d, lo, hi);
    lo = hi;
  }
  return std::numeric_limits<double>::infinity();
}

CameraModel::CameraModel(ImageSize size, PinholeIntrinsics intrinsics, Distortion distortion)
    : size_(size),
      intrinsics_(intrinsics),
      distortion_(distortion),
      max_radius_squared_(max_monotonic_radius_squared(distortion)) {}

Result<CameraModel> CameraModel::create(ImageSize size, PinholeIntrinsics k, Distortion d) {
  if (size.width <= 0 || size.height <= 0) {
    return make_error(fmt::format("camera model: resolution must be positive, got {}x{}",
                                  size.width, size.height));
  }
  auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(k.fx) || !finite(k.fy) || k.fx <= 0 || k.fy <= 0) {
    return make_error(fmt::format("camera model: focal lengths must be positive, got fx={} fy={}",
                                  k.fx, k.fy));
  }
  if (!finite(k.cx) || !finite(k.cy)) {
    return make_error("camera model: principal point must be finite");
  }
  for (double v : {d.k1, d.k2, d.p1, d.p2, d.k3}) {
    if (!finite(v)) return make_error("camera model: distortion coefficients must be finite");
  }
  return CameraModel(size, k, d);
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << intrinsics_.fx, 0, intrinsics_.cx, 0, intrinsics_.fy, intrinsics_.cy, 0, 0, 1;
  return k;
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& normalized) const {
  return apply_lens(distortion_, normalized).distorted;
}

std::optional<Eigen::Vector2d> CameraModel::undistort(const Eigen::Vector2d& distorted) const {
  // Newton's method on distort(n) = distorted, from n = distorted. OpenCV instead runs a
  // fixed number of fixed-point steps, which stops short near the corners of strong lenses.
  // The tolerance 1e-14 in normalized units is ~1e-11 px at f = 1000 px: a few ulps of the
  // double coordinates, so callers see the exact inverse.
  constexpr double kTolerance = 1e-14;
  constexpr int kMaxIterations = 50;
  Eigen::Vector2d n = distorted;
  for (int i = 0; i < kMaxIterations; ++i) {
    const LensValue lens = apply_lens(distortion_, n);
    const Eigen::Vector2d residual = distorted - lens.distorted;
    if (residual.norm() <= kTolerance * std::max(1.0, distorted.norm())) {
      if (n.squaredNorm() > max_radius_squared_) return std::nullopt;
      return n;
    }
    const double det = lens.jacobian.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12) return std::nullopt;
    Eigen::Vector2d step = lens.jacobian.inverse() * residual;
    // Halve the step while it makes the residual worse: keeps Newton from jumping onto the
    // far side of a fold in strongly distorted lenses.
    for (int halvings = 0; halvings < 30; ++halvings) {
      const Eigen::Vector2d candidate = n + step;
      if ((distorted - apply_lens(distortion_, candidate).distorted).norm() < residual.norm()) {
        break;
      }
      step *= 0.5;
    }
    n += step;
    if (!n.allFinite()) return std::nullopt;
  }
  return std::nullopt;
}

Eigen::Vector2d CameraModel::pixel_from_normalized(const Eigen::Vector2d& normalized) const {
  const Eigen::Vector2d d = distort(normalized);
  return {intrinsics_.fx * d.x() + intrinsics_.cx, intrinsics_.fy * d.y() + intrinsics_.cy};
}

std::optional<Eigen::Vector2d> CameraModel::normalized_from_pixel(
    const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - intrinsics_.cx) / intrinsics_.fx,
                                  (pixel.y() - intrinsics_.cy) / intrinsics_.fy);
  return undistort(distorted);
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0.0)) return std::nullopt;  // also rejects NaN
  const Eigen::Vector2d normalized = p.head<2>() / p.z();
  if (normalized.squaredNorm() > max_radius_squared_) return std::nullopt;
  return pixel_from_normalized(normalized);
}

std::optional<Eigen::Vector3d> CameraModel::unproject(const Eigen::Vector2d& pixel) const {
  auto normalized = normalized_from_pixel(pixel);
  if (!normalized) return std::nullopt;
  return Eigen::Vector3d(normalized->x(), normalized->y(), 1.0).normalized();
}

bool CameraModel::contains(const Eigen::Vector2d& pixel) const {
  return pixel.x() >= -0.5 && pixel.y() >= -0.5 && pixel.x() < size_.width - 0.5 &&
         pixel.y() < size_.height - 0.5;
}

Eigen::Matrix4d gl_projection(const CameraModel& model, double near, double far) {
  const auto& k = model.intrinsics();
  const double w = model.size().width, h = model.size().height;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  p(0, 0) = 2 * k.fx / w;
  p(0, 2) = 1 - 2 * (k.cx + 0.5) / w;
  p(1, 1) = 2 * k.fy / h;
  p(1, 2) = 2 * (k.cy + 0.5) / h - 1;
  p(2, 2) = -(far + near) / (far - near);
  p(2, 3) = -2 * far * near / (far - near);
  p(3, 2) = -1;
  return p;
}

}  // namespace touchshell
