#include "touchshell/calib/projector_calibration.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace touchshell::calib {
namespace {

// Hartley's normalisation: centroid to the origin, mean distance sqrt(dim).
template <int D>
Eigen::Matrix<double, D + 1, D + 1> normalising_transform(const std::vector<Eigen::Matrix<double, D, 1>>& points) {
  Eigen::Matrix<double, D, 1> centre = Eigen::Matrix<double, D, 1>::Zero();
  for (const auto& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  double mean = 0;
  for (const auto& p : points) mean += (p - centre).norm();
  mean /= static_cast<double>(points.size());
  const double s = mean > 0 ? std::sqrt(static_cast<double>(D)) / mean : 1.0;
  Eigen::Matrix<double, D + 1, D + 1> t = Eigen::Matrix<double, D + 1, D + 1>::Identity();
  t.template topLeftCorner<D, D>() *= s;
  t.template topRightCorner<D, 1>() = -s * centre;
  return t;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

Status ProjectorCalibrationOptions::check() const {
  if (!(outlier_factor > 1) || min_points < 6 || !(min_depth_spread >= 0)) {
    return make_error("projector calibration: options out of range");
  }
  return {};
}

std::optional<Eigen::Matrix<double, 3, 4>> projection_matrix_dlt(const std::vector<ProjectorCorrespondence>& points) {
  if (points.size() < 6) return std::nullopt;
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3d> xyz;
  for (const auto& p : points) {
    uv.push_back(p.pro2);
    xyz.push_back(p.gfx3);
  }
  const Eigen::Matrix3d t2 = normalising_transform<2>(uv);
  const Eigen::Matrix4d t3 = normalising_transform<3>(xyz);
  Eigen::MatrixXd a(2 * points.size(), 12);
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d u = t2 * uv[i].homogeneous();
    const Eigen::Vector4d x = t3 * xyz[i].homogeneous();
    const auto r = static_cast<Eigen::Index>(2 * i);
    a.row(r) << x.transpose(), Eigen::RowVector4d::Zero(), -u.x() * x.transpose();
    a.row(r + 1) << Eigen::RowVector4d::Zero(), x.transpose(), -u.y() * x.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  // A null space of more than one dimension: the points do not pin P down (all coplanar,
  // or on a line).
  if (!(sv(10) > 1e-9 * sv(0))) return std::nullopt;
  const Eigen::VectorXd v = svd.matrixV().col(11);
  Eigen::Matrix<double, 3, 4> pn;
  pn << v.segment<4>(0).transpose(), v.segment<4>(4).transpose(), v.segment<4>(8).transpose();
  const Eigen::Matrix<double, 3, 4> p = t2.inverse() * pn * t3;
  if (!p.allFinite()) return std::nullopt;
  return p;
}

ProjectionDecomposition decompose_projection(const Eigen::Matrix<double, 3, 4>& P_in) {
  // P is known up to scale and sign: take the sign that makes det M > 0, so that R is a
  // rotation once K's diagonal is made positive.
  Eigen::Matrix<double, 3, 4> P = P_in;
  if (P.leftCols<3>().determinant() < 0) P = -P;
  const Eigen::Matrix3d m = P.leftCols<3>();
  // RQ through QR of the row-reversed transpose: with J the exchange matrix,
  // (J M)^T = Q' R'  =>  M = (J R'^T J) (J Q'^T), upper triangular times orthogonal.
  Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
  j(0, 2) = j(1, 1) = j(2, 0) = 1;
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr((j * m).transpose());
  const Eigen::Matrix3d q = qr.householderQ();
  const Eigen::Matrix3d r = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d k = j * r.transpose() * j;
  Eigen::Matrix3d rot = j * q.transpose();
  // Make K's diagonal positive: K D and D R with D = diag(+-1) leave the product alone.
  for (int i = 0; i < 3; ++i) {
    if (k(i, i) < 0) {
      k.col(i) *= -1;
      rot.row(i) *= -1;
    }
  }
  const double scale = k(2, 2);
  ProjectionDecomposition out;
  out.K = k / scale;
  out.R = rot;
  out.t = out.K.inverse() * P.col(3) / scale;
  // det M > 0 and det K > 0 give det R > 0; guard against rounding anyway.
  if (out.R.determinant() < 0) {
    out.R = -out.R;
    out.t = -out.t;
  }
  return out;
}

Result<ProjectorCalibration> calibrate_projector(const std::vector<ProjectorCorrespondence>& points,
                                                 ImageSize projector, const ProjectorCalibrationOptions& options) {
  if (auto s = options.check(); !s) return s.error();
  if (static_cast<int>(points.size()) < options.min_points) {
    return make_error(fmt::format("projector calibration: {} correspondences, at least {} are needed",
                                  points.size(), options.min_points));
  }
  auto p = projection_matrix_dlt(points);
  if (!p) {
    return make_error("projector calibration: the correspondences do not determine the projector (are the points "
                      "all on one plane?)");
  }
  const ProjectionDecomposition d = decompose_projection(*p);
  // Depth spread along the projector's axis.
  std::vector<double> depth;
  for (const auto& c : points) depth.push_back((d.R * c.gfx3 + d.t).z());
  const auto [near_it, far_it] = std::minmax_element(depth.begin(), depth.end());
  if (!(*near_it > 0)) {
    return make_error("projector calibration: some points lie behind the estimated projector; the "
                      "correspondences are inconsistent");
  }
  std::vector<double> sorted = depth;
  std::sort(sorted.begin(), sorted.end());
  const double spread = sorted[sorted.size() * 95 / 100] - sorted[sorted.size() * 5 / 100];
  if (spread < options.min_depth_spread * median(depth)) {
    return make_error(fmt::format("projector calibration: the points span {:.1f} mm in depth at {:.0f} mm; a "
                                  "nearly flat surface cannot separate the focal length from the distance",
                                  spread, median(depth)));
  }

  ProjectorCalibration out;
  out.points = static_cast<int>(points.size());
  {
    double sum2 = 0;
    for (const auto& c : points) {
      const Eigen::Vector3d x = *p * c.gfx3.homogeneous();
      sum2 += (x.hnormalized() - c.pro2).squaredNorm();
    }
    out.dlt_rms_px = std::sqrt(sum2 / static_cast<double>(points.size()));
  }

  // Refinement: one non-planar view, the DLT's K as the guess.
  std::vector<bool> used(points.size(), true);
  cv::Mat k, dist, rvec, tvec;
  // The model has no skew (OpenCV refuses it as a guess); the DLT's is noise.
  Eigen::Matrix3d k_guess = d.K;
  k_guess(0, 1) = 0;
  cv::eigen2cv(k_guess, k);
  cv::Mat r;
  cv::eigen2cv(d.R, r);
  cv::Rodrigues(r, rvec);
  cv::eigen2cv(d.t, tvec);
  // k1 only (the options say why k2 stays 0).
  int flags = cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_ZERO_TANGENT_DIST | cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3;
  if (!options.radial_distortion) flags |= cv::CALIB_FIX_K1;
  for (int round = 0; round < 2; ++round) {
    std::vector<cv::Point3f> object;
    std::vector<cv::Point2f> image;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!used[i]) continue;
      object.emplace_back(static_cast<float>(points[i].gfx3.x()), static_cast<float>(points[i].gfx3.y()),
                          static_cast<float>(points[i].gfx3.z()));
      image.emplace_back(static_cast<float>(points[i].pro2.x()), static_cast<float>(points[i].pro2.y()));
    }
    if (static_cast<int>(object.size()) < options.min_points) {
      return make_error(fmt::format("projector calibration: only {} consistent correspondences remain", object.size()));
    }
    std::vector<cv::Mat> rvecs{rvec.clone()}, tvecs{tvec.clone()};
    dist = cv::Mat::zeros(1, 5, CV_64F);
    try {
      cv::calibrateCamera(std::vector<std::vector<cv::Point3f>>{object}, std::vector<std::vector<cv::Point2f>>{image},
                          cv::Size(projector.width, projector.height), k, dist, rvecs, tvecs, flags,
                          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
    } catch (const cv::Exception& e) {
      return make_error(fmt::format("projector calibration: refinement failed: {}", e.what()));
    }
    rvec = rvecs[0];
    tvec = tvecs[0];
    // Residuals of every point, used or not.
    std::vector<cv::Point3f> all_object;
    for (const auto& c : points) {
      all_object.emplace_back(static_cast<float>(c.gfx3.x()), static_cast<float>(c.gfx3.y()), static_cast<float>(c.gfx3.z()));
    }
    std::vector<cv::Point2f> projected;
    cv::projectPoints(all_object, rvec, tvec, k, dist, projected);
    std::vector<double> errors(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      errors[i] = std::hypot(projected[i].x - points[i].pro2.x(), projected[i].y - points[i].pro2.y());
    }
    std::vector<double> used_errors;
    for (size_t i = 0; i < points.size(); ++i) {
      if (used[i]) used_errors.push_back(errors[i]);
    }
    const double limit = std::max(1.0, options.outlier_factor * median(used_errors));
    if (round == 0) {
      for (size_t i = 0; i < points.size(); ++i) used[i] = errors[i] <= limit;
    } else {
      double sum2 = 0;
      out.points_used = 0;
      for (size_t i = 0; i < points.size(); ++i) {
        if (!used[i]) continue;
        sum2 += errors[i] * errors[i];
        ++out.points_used;
      }
      out.rms_px = std::sqrt(sum2 / std::max(1, out.points_used));
    }
  }
  Eigen::Matrix3d k_e, r_e;
  cv::cv2eigen(k, k_e);
  cv::Mat r_cv;
  cv::Rodrigues(rvec, r_cv);
  cv::cv2eigen(r_cv, r_e);
  Eigen::Vector3d t_e;
  cv::cv2eigen(tvec, t_e);
  auto model = CameraModel::create(projector, {k_e(0, 0), k_e(1, 1), k_e(0, 2), k_e(1, 2)},
                                   {dist.at<double>(0), dist.at<double>(1), 0, 0, 0});
  if (!model) return make_error("projector calibration: the refined model is invalid: " + model.error().message);
  out.model = *model;
  out.projector_from_gfx3 = Rigid3d(r_e, t_e);
  return out;
}

}  // namespace touchshell::calib
