#include "touchshell/calib/camera_calibration.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <numeric>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "touchshell/core/log.h"

namespace touchshell::calib {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("calib");
  return l;
}

Rigid3d from_rvec(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Matrix3d m;
  cv::cv2eigen(r, m);
  return {m, Eigen::Vector3d(tvec[0], tvec[1], tvec[2])};
}

Eigen::Matrix3d rotation_of(const Eigen::Vector3d& rvec) {
  const double angle = rvec.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rvec / angle).toRotationMatrix();
}

Eigen::Vector3d rvec_of(const Eigen::Quaterniond& q) {
  const Eigen::AngleAxisd aa(q);
  return aa.axis() * aa.angle();
}

CameraModel model_of(const cv::Mat& k, const cv::Mat& d, ImageSize size) {
  const auto at = [&](int i) { return i < static_cast<int>(d.total()) ? d.at<double>(i) : 0.0; };
  return CameraModel(size, {k.at<double>(0, 0), k.at<double>(1, 1), k.at<double>(0, 2), k.at<double>(1, 2)},
                     {at(0), at(1), at(2), at(3), at(4)});
}

cv::Mat k_of(const CameraModel& m) {
  cv::Mat k;
  cv::eigen2cv(m.K(), k);
  return k;
}

cv::Mat d_of(const CameraModel& m) {
  const auto& d = m.distortion();
  return (cv::Mat_<double>(1, 5) << d.k1, d.k2, d.p1, d.p2, d.k3);
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The joint refinement: every camera's intrinsics and pose (but camera 0's pose) and every
// board pose, against every corner seen. Sharing the board poses between cameras constrains
// each camera's intrinsics more than its own views could.
struct JointProblem {
  struct Observation {
    size_t camera;
    size_t board;  // index into the board poses
    const CornerView* corners;
  };
  std::vector<CameraModel> models;  // the starting values (and sizes)
  std::vector<int> intrinsic_param;  // offset of camera c's fx fy cx cy k1 k2 p1 p2 k3
  bool fix_k3 = false;               // k3 stays 0 (its parameter is then inert)
  std::vector<int> camera_param;  // offset of camera c's 6 pose parameters; -1 for camera 0
  size_t board_param0 = 0;        // offset of the first board pose
  std::vector<Eigen::Vector3d> object;
  std::vector<Observation> observations;
  size_t residual_count = 0;

  CameraModel model(const Eigen::VectorXd& x, size_t c) const {
    if (intrinsic_param[c] < 0) return models[c];
    const auto o = static_cast<Eigen::Index>(intrinsic_param[c]);
    return CameraModel(models[c].size(), {x[o], x[o + 1], x[o + 2], x[o + 3]},
                       {x[o + 4], x[o + 5], x[o + 6], x[o + 7], fix_k3 ? 0.0 : x[o + 8]});
  }
  Rigid3d camera_from_gfx3(const Eigen::VectorXd& x, size_t c) const {
    if (camera_param[c] < 0) return {};
    const auto o = static_cast<Eigen::Index>(camera_param[c]);
    return {rotation_of(x.segment<3>(o)), x.segment<3>(o + 3)};
  }
  Rigid3d gfx3_from_board(const Eigen::VectorXd& x, size_t b) const {
    const auto o = static_cast<Eigen::Index>(board_param0 + 6 * b);
    return {rotation_of(x.segment<3>(o)), x.segment<3>(o + 3)};
  }
  void residuals(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    std::vector<CameraModel> current;
    for (size_t c = 0; c < models.size(); ++c) current.push_back(model(x, c));
    Eigen::Index i = 0;
    for (const auto& obs : observations) {
      const Rigid3d camera_from_board = camera_from_gfx3(x, obs.camera) * gfx3_from_board(x, obs.board);
      for (size_t k = 0; k < obs.corners->corners.size(); ++k) {
        auto pixel = current[obs.camera].project(camera_from_board * object[static_cast<size_t>(obs.corners->id(k))]);
        const cv::Point2f& seen = obs.corners->corners[k];
        // A point pushed behind the camera by a bad step: a large residual, not a crash.
        f[i++] = pixel ? pixel->x() - seen.x : 1e3;
        f[i++] = pixel ? pixel->y() - seen.y : 1e3;
      }
    }
  }
};

struct JointFunctor {
  using Scalar = double;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  const JointProblem* problem;
  int n;
  int inputs() const { return n; }
  int values() const { return static_cast<int>(problem->residual_count); }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
    problem->residuals(x, f);
    return 0;
  }
};

// A view calibration can use: a checkerboard's every corner, or enough numbered ones of a
// ChArUco board's, each a corner of the board.
bool usable(const CornerView& v, size_t board_corners) {
  if (v.ids.empty()) return v.corners.size() == board_corners;
  if (v.ids.size() != v.corners.size() || v.corners.size() < kMinCharucoCorners) return false;
  return std::all_of(v.ids.begin(), v.ids.end(), [&](int id) { return id >= 0 && static_cast<size_t>(id) < board_corners; });
}

std::vector<cv::Point3f> object_points_of(const CornerView& v, const std::vector<cv::Point3f>& object) {
  std::vector<cv::Point3f> out;
  for (size_t k = 0; k < v.corners.size(); ++k) out.push_back(object[static_cast<size_t>(v.id(k))]);
  return out;
}

// OpenCV places each ChArUco corner from the markers beside it and refines it in a window
// small enough to miss the markers' edges; now and then one settles a pixel or more away. A
// board is a grid under a perspective map, so a corner must lie where the homography of its
// found neighbours (the 3 x 3 around it) puts it; one that does not, by more than this, is
// dropped. (Corners with fewer than five neighbours found, at the grid's corners or next to
// missing ones, cannot be checked so.)
constexpr double kStrayCornerPx = 1.0;

// How far corner `id` lies from where the homography of its found neighbours puts it; -1
// when fewer than five neighbours were found (four fit any point; a fifth checks).
double off_grid_px(int id, const std::map<int, cv::Point2f>& at, int nx) {
  const int i = id % nx;
  std::vector<cv::Point2f> grid, image;
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      if ((di == 0 && dj == 0) || i + di < 0 || i + di >= nx) continue;  // rows past the ends are simply not found
      auto it = at.find(id + dj * nx + di);
      if (it == at.end()) continue;
      grid.emplace_back(static_cast<float>(di), static_cast<float>(dj));
      image.push_back(it->second);
    }
  }
  if (grid.size() < 5) return -1;
  const cv::Mat h = cv::findHomography(grid, image, 0);
  if (h.empty()) return -1;
  std::vector<cv::Point2f> predicted;
  cv::perspectiveTransform(std::vector<cv::Point2f>{{0, 0}}, predicted, h);
  return cv::norm(predicted[0] - at.at(id));
}

}  // namespace

// Drops the worst corner while it is off the grid, and looks again: a stray corner also
// pulls its neighbours' fits, which are checked again without it.
BoardCorners drop_stray_corners(const BoardCorners& found, const CheckerboardSpec& spec) {
  std::map<int, cv::Point2f> at;
  for (size_t k = 0; k < found.size(); ++k) at[found.id(k)] = found[k];
  while (true) {
    int worst = -1;
    double worst_px = kStrayCornerPx;
    for (const auto& [id, p] : at) {
      const double off = off_grid_px(id, at, spec.inner_x());
      if (off > worst_px) {
        worst_px = off;
        worst = id;
      }
    }
    if (worst < 0) break;
    at.erase(worst);
  }
  BoardCorners out;
  for (const auto& [id, p] : at) {
    out.ids.push_back(id);
    out.points.push_back(p);
  }
  return out;
}

Status CameraCalibrationOptions::check() const {
  if (!(max_view_rms_px > 0)) return make_error("camera calibration: max_view_rms_px must be > 0");
  if (min_views < 3) return make_error("camera calibration: min_views must be at least 3");
  if (min_common_views < 1) return make_error("camera calibration: min_common_views must be at least 1");
  if (max_iterations < 1) return make_error("camera calibration: max_iterations must be at least 1");
  return {};
}

std::vector<cv::Point3f> board_points(const CheckerboardSpec& spec) {
  std::vector<cv::Point3f> points;
  for (int j = 0; j < spec.inner_y(); ++j) {
    for (int i = 0; i < spec.inner_x(); ++i) {
      points.emplace_back(static_cast<float>(i * spec.square_mm), static_cast<float>(j * spec.square_mm), 0.0f);
    }
  }
  return points;
}

std::optional<std::vector<cv::Point2f>> detect_corners(const cv::Mat& grey, const CheckerboardSpec& spec, bool quick_reject) {
  std::vector<cv::Point2f> corners;
  const cv::Size pattern(spec.inner_x(), spec.inner_y());
  const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | (quick_reject ? cv::CALIB_CB_FAST_CHECK : 0);
  if (!cv::findChessboardCorners(grey, pattern, corners, flags)) {
    return std::nullopt;
  }
  // The window spans most of a square at the sizes the rig sees (15-25 px), which averages the
  // noise along the edges.
  cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 60, 1e-4));
  return corners;
}

std::optional<BoardCorners> detect_board(const cv::Mat& grey, const CheckerboardSpec& spec, bool quick_reject) {
  if (!spec.charuco()) {
    auto corners = detect_corners(grey, spec, quick_reject);
    if (!corners) return std::nullopt;
    return BoardCorners(std::move(*corners));
  }
  const ArucoDictionary* d = aruco_dictionary(spec.dictionary);
  if (d == nullptr) return std::nullopt;  // check(spec) names it; callers check the spec first
  // OpenCV's objects are built per call: a few microseconds next to the search, and no
  // state shared between the threads that search the cameras' frames.
  const auto dictionary = cv::aruco::getPredefinedDictionary(d->opencv_id);
  const auto board = cv::aruco::CharucoBoard::create(spec.squares_x, spec.squares_y, static_cast<float>(spec.square_mm),
                                                     static_cast<float>(spec.marker_mm), dictionary);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(grey, dictionary, marker_corners, marker_ids);
  if (marker_ids.size() < 2) return std::nullopt;
  BoardCorners out;
  // Each corner from the markers beside it, then refined to sub-pixel with a window kept
  // clear of the markers' own edges.
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, grey, board, out.points, out.ids);
  out = drop_stray_corners(out, spec);
  if (out.points.size() < kMinCharucoCorners) return std::nullopt;
  std::set<int> rows, cols;
  for (int id : out.ids) {
    rows.insert(id / spec.inner_x());
    cols.insert(id % spec.inner_x());
  }
  if (rows.size() < 2 || cols.size() < 2) return std::nullopt;
  return out;
}

Result<IntrinsicsResult> calibrate_intrinsics(const CameraObservations& cam, const CheckerboardSpec& spec,
                                              const CameraCalibrationOptions& options) {
  if (auto status = options.check(); !status) return status.error();
  const std::vector<cv::Point3f> object = board_points(spec);
  std::vector<const CornerView*> used;
  for (const auto& v : cam.views) {
    if (usable(v, object.size())) used.push_back(&v);
  }
  IntrinsicsResult result;
  std::map<int, ViewReport> reports;
  for (int pass = 0; pass < 2; ++pass) {
    if (static_cast<int>(used.size()) < options.min_views) {
      return make_error(fmt::format("camera {}: the board was found in {} usable view(s); at least {} are needed",
                                    cam.name, used.size(), options.min_views));
    }
    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    for (const auto* v : used) {
      object_points.push_back(object_points_of(*v, object));
      image_points.push_back(v->corners);
    }
    cv::Mat k, d, per_view;
    std::vector<cv::Mat> rvecs, tvecs;
    const int flags = options.fix_k3 ? cv::CALIB_FIX_K3 : 0;
    result.rms_px = cv::calibrateCamera(object_points, image_points, cv::Size(cam.size.width, cam.size.height), k, d,
                                        rvecs, tvecs, cv::noArray(), cv::noArray(), per_view, flags,
                                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
    result.model = model_of(k, d, cam.size);
    result.camera_from_board.clear();
    std::vector<double> errors;
    for (size_t i = 0; i < used.size(); ++i) {
      errors.push_back(per_view.at<double>(static_cast<int>(i)));
      reports[used[i]->view] = {used[i]->view, errors.back(), true, ""};
      result.camera_from_board.emplace_back(used[i]->view, from_rvec(rvecs[i], tvecs[i]));
    }
    if (pass == 1) break;
    const double limit = std::max(options.max_view_rms_px, 3 * median(errors));
    std::vector<const CornerView*> kept;
    for (size_t i = 0; i < used.size(); ++i) {
      if (errors[i] <= limit) {
        kept.push_back(used[i]);
      } else {
        reports[used[i]->view] = {used[i]->view, errors[i], false,
                                  fmt::format("RMS {:.2f} px over the limit {:.2f} px", errors[i], limit)};
      }
    }
    if (kept.size() == used.size()) break;
    used = kept;
  }
  for (auto& [view, report] : reports) result.views.push_back(report);
  logger().info("camera {}: intrinsics from {} views, RMS {:.3f} px, f = ({:.1f}, {:.1f}), c = ({:.1f}, {:.1f})",
                cam.name, used.size(), result.rms_px, result.model.intrinsics().fx, result.model.intrinsics().fy,
                result.model.intrinsics().cx, result.model.intrinsics().cy);
  return result;
}

Result<CameraRigCalibration> calibrate_cameras(const std::vector<CameraObservations>& cameras,
                                               const CheckerboardSpec& spec,
                                               const CameraCalibrationOptions& options) {
  if (auto status = options.check(); !status) return status.error();
  if (cameras.empty()) return make_error("camera calibration: no cameras");
  if (auto status = check(spec); !status) return make_error("camera calibration: " + status.error().message);
  CameraRigCalibration out;
  std::vector<std::optional<IntrinsicsResult>> intrinsics(cameras.size());
  for (size_t c = 0; c < cameras.size(); ++c) {
    auto r = calibrate_intrinsics(cameras[c], spec, options);
    CalibratedCamera cal;
    cal.name = cameras[c].name;
    if (r) {
      cal.model = r->model;
      cal.rms_px = r->rms_px;
      cal.views = r->views;
      intrinsics[c] = std::move(*r);
    } else {
      out.failures.push_back(r.error().message);
    }
    out.cameras.push_back(std::move(cal));
  }

  // Stereo over every pair with enough shared views.
  const std::vector<cv::Point3f> object = board_points(spec);
  std::map<std::pair<size_t, size_t>, Rigid3d> b_from_a;
  auto corners_of = [&](size_t c, int view) -> const CornerView* {
    if (!intrinsics[c]) return nullptr;
    for (const auto& r : intrinsics[c]->views) {
      if (r.view == view && !r.used) return nullptr;
    }
    for (const auto& v : cameras[c].views) {
      if (v.view == view && usable(v, object.size())) return &v;
    }
    return nullptr;
  };
  for (size_t a = 0; a < cameras.size(); ++a) {
    for (size_t b = a + 1; b < cameras.size(); ++b) {
      if (!intrinsics[a] || !intrinsics[b]) continue;
      std::vector<std::vector<cv::Point3f>> object_points;
      std::vector<std::vector<cv::Point2f>> points_a, points_b;
      for (const auto& v : cameras[a].views) {
        const auto* ca = corners_of(a, v.view);
        const auto* cb = corners_of(b, v.view);
        if (!ca || !cb) continue;
        // The corners both cameras found (all of a checkerboard's).
        std::vector<cv::Point3f> o;
        std::vector<cv::Point2f> pa, pb;
        std::map<int, size_t> in_b;
        for (size_t k = 0; k < cb->corners.size(); ++k) in_b[cb->id(k)] = k;
        for (size_t k = 0; k < ca->corners.size(); ++k) {
          auto it = in_b.find(ca->id(k));
          if (it == in_b.end()) continue;
          o.push_back(object[static_cast<size_t>(ca->id(k))]);
          pa.push_back(ca->corners[k]);
          pb.push_back(cb->corners[it->second]);
        }
        if ((ca->ids.empty() && cb->ids.empty()) || o.size() >= kMinCharucoCorners) {
          object_points.push_back(std::move(o));
          points_a.push_back(std::move(pa));
          points_b.push_back(std::move(pb));
        }
      }
      PairReport pair{a, b, static_cast<int>(object_points.size()), 0};
      if (pair.common_views >= options.min_common_views) {
        cv::Mat ka = k_of(intrinsics[a]->model), da = d_of(intrinsics[a]->model);
        cv::Mat kb = k_of(intrinsics[b]->model), db = d_of(intrinsics[b]->model);
        cv::Mat r, t, e, f;
        pair.rms_px = cv::stereoCalibrate(object_points, points_a, points_b, ka, da, kb, db,
                                          cv::Size(cameras[a].size.width, cameras[a].size.height), r, t, e, f,
                                          cv::CALIB_FIX_INTRINSIC,
                                          cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
        Eigen::Matrix3d rm;
        Eigen::Vector3d tv;
        cv::cv2eigen(r, rm);
        cv::cv2eigen(t, tv);
        b_from_a[{a, b}] = Rigid3d(rm, tv);
        b_from_a[{b, a}] = Rigid3d(rm, tv).inverse();
      }
      out.pairs.push_back(pair);
    }
  }

  // Global poses: grow a tree from camera 0, always along the pair with the most shared
  // views (the best-conditioned link), so that no camera is placed through a weak one.
  std::vector<std::optional<Rigid3d>> camera_from_gfx3(cameras.size());
  if (intrinsics[0]) camera_from_gfx3[0] = Rigid3d();
  for (bool grew = true; grew;) {
    grew = false;
    const PairReport* best = nullptr;
    for (const auto& p : out.pairs) {
      if (p.common_views < options.min_common_views) continue;
      const bool a_in = camera_from_gfx3[p.camera_a].has_value(), b_in = camera_from_gfx3[p.camera_b].has_value();
      if (a_in != b_in && (best == nullptr || p.common_views > best->common_views)) best = &p;
    }
    if (best != nullptr) {
      const size_t from = camera_from_gfx3[best->camera_a] ? best->camera_a : best->camera_b;
      const size_t to = from == best->camera_a ? best->camera_b : best->camera_a;
      camera_from_gfx3[to] = b_from_a.at({from, to}) * *camera_from_gfx3[from];
      grew = true;
    }
  }
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (intrinsics[c] && !camera_from_gfx3[c]) {
      out.failures.push_back(fmt::format("camera {}: shares fewer than {} board views with the placed cameras; "
                                         "add views that it and another camera both see",
                                         cameras[c].name, options.min_common_views));
    }
  }

  // Joint refinement over everything that was placed.
  JointProblem problem;
  for (const auto& p : object) problem.object.emplace_back(p.x, p.y, p.z);
  std::vector<double> x0;
  problem.camera_param.assign(cameras.size(), -1);
  problem.intrinsic_param.assign(cameras.size(), -1);
  problem.fix_k3 = options.fix_k3;
  for (size_t c = 0; c < cameras.size(); ++c) {
    problem.models.push_back(out.cameras[c].model);
    if (!camera_from_gfx3[c]) continue;
    problem.intrinsic_param[c] = static_cast<int>(x0.size());
    const auto& k = out.cameras[c].model.intrinsics();
    const auto& d = out.cameras[c].model.distortion();
    x0.insert(x0.end(), {k.fx, k.fy, k.cx, k.cy, d.k1, d.k2, d.p1, d.p2, options.fix_k3 ? 0.0 : d.k3});
    if (c == 0) continue;
    problem.camera_param[c] = static_cast<int>(x0.size());
    const Eigen::Vector3d r = rvec_of(camera_from_gfx3[c]->rotation);
    x0.insert(x0.end(), {r.x(), r.y(), r.z()});
    const Eigen::Vector3d& t = camera_from_gfx3[c]->translation;
    x0.insert(x0.end(), {t.x(), t.y(), t.z()});
  }
  problem.board_param0 = x0.size();
  std::map<int, size_t> board_index;
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!camera_from_gfx3[c]) continue;
    for (const auto& [view, camera_from_board] : intrinsics[c]->camera_from_board) {
      if (board_index.count(view) == 0) {
        // The first camera that saw the pose places it in GFX3.
        const Rigid3d gfx3_from_board = camera_from_gfx3[c]->inverse() * camera_from_board;
        board_index[view] = board_index.size();
        const Eigen::Vector3d r = rvec_of(gfx3_from_board.rotation);
        x0.insert(x0.end(), {r.x(), r.y(), r.z()});
        x0.insert(x0.end(), {gfx3_from_board.translation.x(), gfx3_from_board.translation.y(),
                             gfx3_from_board.translation.z()});
      }
      problem.observations.push_back({c, board_index.at(view), corners_of(c, view)});
    }
  }
  problem.residual_count = 0;
  for (const auto& obs : problem.observations) problem.residual_count += 2 * obs.corners->corners.size();
  Eigen::VectorXd x = Eigen::Map<Eigen::VectorXd>(x0.data(), static_cast<Eigen::Index>(x0.size()));
  if (!problem.observations.empty()) {
    JointFunctor functor{&problem, static_cast<int>(x.size())};
    Eigen::NumericalDiff<JointFunctor> numeric(functor);
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<JointFunctor>> lm(numeric);
    lm.parameters.maxfev = options.max_iterations * (static_cast<int>(x.size()) + 1);
    lm.parameters.xtol = 1e-12;
    lm.parameters.ftol = 1e-12;
    lm.minimize(x);
    Eigen::VectorXd f(static_cast<Eigen::Index>(problem.residual_count));
    problem.residuals(x, f);
    out.joint_rms_px = std::sqrt(f.squaredNorm() / (f.size() / 2.0));
    // Each camera's share of the residuals, for the report.
    Eigen::Index i = 0;
    std::vector<double> sum(cameras.size(), 0);
    std::vector<size_t> count(cameras.size(), 0);
    for (const auto& obs : problem.observations) {
      const auto n = static_cast<Eigen::Index>(2 * obs.corners->corners.size());
      sum[obs.camera] += f.segment(i, n).squaredNorm();
      count[obs.camera] += obs.corners->corners.size();
      i += n;
    }
    for (size_t c = 0; c < cameras.size(); ++c) {
      if (count[c] > 0) out.cameras[c].joint_rms_px = std::sqrt(sum[c] / count[c]);
    }
  }
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!camera_from_gfx3[c]) continue;
    out.cameras[c].camera_from_gfx3 = problem.camera_from_gfx3(x, c);
    out.cameras[c].model = problem.model(x, c);
  }
  logger().info("camera rig: {} of {} cameras placed, joint RMS {:.3f} px over {} views",
                std::count_if(camera_from_gfx3.begin(), camera_from_gfx3.end(), [](const auto& p) { return p.has_value(); }),
                cameras.size(), out.joint_rms_px, board_index.size());
  return out;
}

}  // namespace touchshell::calib
