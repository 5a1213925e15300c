#include "touchshell/render/content_fit.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <optional>

#include "touchshell/core/ray_caster.h"

namespace touchshell::render {
namespace {

struct Similarity {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  Eigen::Vector3d inverse(const Eigen::Vector3d& y) const { return rotation.transpose() * (y - translation) / scale; }
};

// The first surface point on the ray from `origin` along `direction` (unit), if any.
std::optional<Eigen::Vector3f> first_hit(const RayCaster& caster, const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) {
  Ray ray;
  ray.origin = origin;
  ray.direction = direction;
  const RayHit hit = caster.cast(ray);
  if (!hit.hit) return std::nullopt;
  return origin + hit.distance * direction;
}

// A content landmark and where the scan has it.
struct Pin {
  std::string name;
  Eigen::Vector3d content, scan;
  double confidence = 1;
};

// The landmarks the content has and the scan shows clearly enough, the nose tip first.
std::vector<Pin> pins_of(const HeadContent& content, const ScanLandmarks& found, double min_confidence) {
  std::vector<Pin> pins;
  const FoundLandmark& nose = found[FaceLandmark::nose_tip];
  if (nose.found && nose.confidence >= min_confidence) pins.push_back({"nose_tip", content.landmarks.nose_tip.cast<double>(), nose.position, nose.confidence});
  for (const auto& [name, at] : content.landmarks.face) {
    const auto which = face_landmark_from_name(name);
    if (!which) continue;
    const FoundLandmark& l = found[*which];
    if (l.found && l.confidence >= min_confidence) pins.push_back({name, at.cast<double>(), l.position, l.confidence});
  }
  return pins;
}

// A smooth displacement of space that moves each of a few points exactly onto its target
// and fades to nothing 100 mm from all of them: radial basis functions with Wendland's
// compactly supported kernel (C2, positive definite in 3D), so that the back of the head is
// not dragged by what the face needed. Written here, as an n-square solve, because OpenCV's
// thin-plate spline is 2D only and Eigen has none.
struct PinWarp {
  static constexpr double kSupportMm = 100;
  std::vector<Eigen::Vector3d> at;
  Eigen::MatrixX3d weights;
  static double kernel(double r) {
    const double q = r / kSupportMm;
    return q >= 1 ? 0.0 : std::pow(1 - q, 4) * (4 * q + 1);
  }
  Eigen::Vector3d operator()(const Eigen::Vector3d& x) const {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < at.size(); ++i) d += kernel((x - at[i]).norm()) * weights.row(static_cast<Eigen::Index>(i)).transpose();
    return d;
  }
};

std::optional<PinWarp> pin_warp(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to) {
  const auto n = static_cast<Eigen::Index>(from.size());
  Eigen::MatrixXd a(n, n);
  Eigen::MatrixX3d b(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) a(i, j) = PinWarp::kernel((from[static_cast<size_t>(i)] - from[static_cast<size_t>(j)]).norm());
    b.row(i) = (to[static_cast<size_t>(i)] - from[static_cast<size_t>(i)]).transpose();
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(a);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::MatrixX3d x = ldlt.solve(b);
  if (!x.allFinite()) return std::nullopt;
  return PinWarp{from, x};
}

// The similarity that takes content landmarks onto the scan's, fitted to the largest set
// that agrees with one within `inlier_mm` (every four-landmark subset tried, then a refit on
// its agreeing set): a landmark found in the wrong place (a hollow that is not a canthus) is
// left out instead of dragging the face. Empty with fewer than `min_inliers` agreeing.
struct LandmarkPlacement {
  Similarity similarity;
  std::vector<size_t> inliers;
};

Similarity umeyama_of(const std::vector<Pin>& pins, const std::vector<size_t>& use) {
  Eigen::Matrix3Xd from(3, static_cast<Eigen::Index>(use.size())), to(3, static_cast<Eigen::Index>(use.size()));
  for (size_t k = 0; k < use.size(); ++k) from.col(static_cast<Eigen::Index>(k)) = pins[use[k]].content, to.col(static_cast<Eigen::Index>(k)) = pins[use[k]].scan;
  const Eigen::Matrix4d m = Eigen::umeyama(from, to, true);
  Similarity s;
  s.scale = m.topLeftCorner<3, 3>().col(0).norm();
  s.rotation = m.topLeftCorner<3, 3>() / s.scale;
  s.translation = m.topRightCorner<3, 1>();
  return s;
}

std::optional<LandmarkPlacement> place_by_landmarks(const std::vector<Pin>& pins, double inlier_mm, size_t min_inliers) {
  const size_t n = pins.size();
  if (n < std::max<size_t>(min_inliers, 4)) return std::nullopt;
  const auto agreeing = [&](const Similarity& s) {
    std::vector<size_t> in;
    for (size_t i = 0; i < n; ++i) {
      if ((s(pins[i].content) - pins[i].scan).norm() < inlier_mm) in.push_back(i);
    }
    return in;
  };
  std::vector<size_t> best;
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      for (size_t c = b + 1; c < n; ++c) {
        for (size_t d = c + 1; d < n; ++d) {
          const Similarity s = umeyama_of(pins, {a, b, c, d});
          if (!s.rotation.allFinite() || !std::isfinite(s.scale)) continue;
          std::vector<size_t> in = agreeing(s);
          if (in.size() > best.size()) best = std::move(in);
        }
      }
    }
  }
  if (best.size() < min_inliers) return std::nullopt;
  LandmarkPlacement out{umeyama_of(pins, best), {}};
  out.inliers = agreeing(out.similarity);
  if (out.inliers.size() < min_inliers) return std::nullopt;
  return out;
}

}  // namespace

FaceFrame face_frame_from_projector(const Rigid3d& projector_from_gfx3) {
  const Eigen::Matrix3d gfx3_from_projector = projector_from_gfx3.rotation_matrix().transpose();
  return {gfx3_from_projector * Eigen::Vector3d::UnitZ(), gfx3_from_projector * -Eigen::Vector3d::UnitY()};
}

Result<FittedHead> fit_to_surface(const HeadContent& content, const TriangleMesh& surface, const FaceFrame& frame, const FitOptions& o) {
  if (auto s = validate_content(content); !s) return s.error();
  if (surface.positions.size() < 100 || surface.triangles.empty()) return make_error("content fit: the scanned surface has too few points to fit to");
  const Eigen::Vector3d forward = frame.forward.normalized();
  Eigen::Vector3d up = frame.up - frame.up.dot(forward) * forward;
  if (up.norm() < 1e-6) return make_error("content fit: the face's up is parallel to its forward direction");
  up.normalize();
  const TriangleMesh template_skin = skin_mesh(content);

  // 1 and 2: orientation from the projector, the content's landmarks onto the scan's. With
  // six or more on both that one similarity brings together, that similarity (Umeyama's);
  // else the nose tip alone onto the scan's, at the projector's orientation.
  auto found = find_face_landmarks(surface, frame);
  if (!found) return found.error();
  std::vector<Pin> pins = o.pin_landmarks ? pins_of(content, *found, o.min_landmark_confidence) : std::vector<Pin>{};
  Similarity t;
  t.rotation.col(0) = up.cross(forward);  // content +x, the patient's left
  t.rotation.col(1) = up;
  t.rotation.col(2) = forward;
  const Eigen::Vector3d nose_scan = (*found)[FaceLandmark::nose_tip].found ? (*found)[FaceLandmark::nose_tip].position : nose_tip_of(surface, forward);
  t.translation = nose_scan - t.rotation * content.landmarks.nose_tip.cast<double>();
  FitReport report;
  {
    const auto placement = place_by_landmarks(pins, o.landmark_inlier_mm, o.min_landmarks);
    // Trusted only near the projector's orientation (the projector's frame cannot be far off)
    // and at a plausible scale.
    const bool plausible = placement && Eigen::AngleAxisd(placement->similarity.rotation * t.rotation.transpose()).angle() < 0.5 &&
                           placement->similarity.scale >= o.min_scale && placement->similarity.scale <= o.max_scale;
    std::vector<Pin> kept;
    if (plausible) {
      t = placement->similarity;
      for (size_t i : placement->inliers) kept.push_back(pins[i]);
    }
    for (const Pin& p : pins) {
      if (std::none_of(kept.begin(), kept.end(), [&](const Pin& k) { return k.name == p.name; })) report.landmarks_left_out.push_back(p.name);
    }
    pins = std::move(kept);
  }

  // 3: ICP, scan points paired with their closest points on the content's skin, each round
  // a linearised point-to-plane step for the similarity (rotation, translation, scale about
  // the scan's centre). Point-to-plane, because point-to-point creeps along a smooth face and
  // trades scale for sliding before it converges.
  TriangleMesh skin_for_query = template_skin;
  auto skin_caster = RayCaster::create(skin_for_query);
  if (!skin_caster) return skin_caster.error();
  const size_t step = std::max<size_t>(1, surface.positions.size() / std::max<size_t>(1, o.icp_samples));
  Eigen::Vector3d centre_of_scan = Eigen::Vector3d::Zero();
  size_t samples = 0;
  for (size_t i = 0; i < surface.positions.size(); i += step, ++samples) centre_of_scan += surface.positions[i].cast<double>();
  centre_of_scan /= static_cast<double>(samples);
  for (int round = 0; round < o.icp_rounds; ++round) {
    struct Pair {
      Eigen::Vector3d placed, normal, scan;
      double distance;
    };
    std::vector<Pair> pairs;
    for (size_t i = 0; i < surface.positions.size(); i += step) {
      const Eigen::Vector3d scan = surface.positions[i].cast<double>();
      const ClosestPoint c = skin_caster->closest_point(t.inverse(scan).cast<float>(), static_cast<float>(o.max_pair_mm / t.scale));
      if (!c.found) continue;
      const Triangle& tri = template_skin.triangles[c.triangle];
      const Eigen::Vector3d a = template_skin.positions[tri[0]].cast<double>(), b = template_skin.positions[tri[1]].cast<double>(),
                            e = template_skin.positions[tri[2]].cast<double>();
      const Eigen::Vector3d n = (b - a).cross(e - a);
      if (n.norm() < 1e-9) continue;  // a collapsed triangle (the closed mouth) has no plane
      pairs.push_back({t(c.point.cast<double>()), t.rotation * n.normalized(), scan, c.distance * t.scale});
    }
    if (pairs.size() < 20) return make_error(fmt::format("content fit: only {} scan points lie within {} mm of the content's skin; is the face frame right?", pairs.size(), o.max_pair_mm));
    // Pairs beyond three times the median are parts one side lacks (the scan's rim, ears).
    std::vector<double> sorted;
    for (const Pair& p : pairs) sorted.push_back(p.distance);
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double keep = std::max(3 * sorted[sorted.size() / 2], 1.0);
    // Unknowns: rotation w (3), translation d (3), relative scale change g, about the scan's
    // centre: x' = x + w x (x - c) + d + g (x - c).
    Eigen::Matrix<double, 7, 7> normal_matrix = Eigen::Matrix<double, 7, 7>::Zero();
    Eigen::Matrix<double, 7, 1> rhs = Eigen::Matrix<double, 7, 1>::Zero();
    const auto add_row = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& n, double residual, double weight) {
      Eigen::Matrix<double, 7, 1> row;
      const Eigen::Vector3d a = x - centre_of_scan;
      row << a.cross(n), n, a.dot(n);
      normal_matrix += weight * row * row.transpose();
      rhs -= weight * row * residual;
    };
    size_t kept = 0;
    double sum2 = 0;
    for (const Pair& p : pairs) {
      if (p.distance > keep) continue;
      add_row(p.placed, p.normal, (p.placed - p.scan).dot(p.normal), 1.0);
      sum2 += p.distance * p.distance;
      ++kept;
    }
    // The landmarks hold the fit where the face is smooth and would let it slide. With only
    // the nose, it holds the first third of the rounds (a tenth of the rest's weight), and the
    // rest are free, since one landmark is found to within several millimetres. With more,
    // together a tenth of the rest's weight in every round: the similarity's best compromise
    // between them and the surface; the warp then puts each on its own.
    if (!pins.empty()) {
      double total = 0;
      for (const Pin& p : pins) total += p.confidence;
      for (const Pin& p : pins) {
        const Eigen::Vector3d x = t(p.content);
        for (int k = 0; k < 3; ++k) add_row(x, Eigen::Vector3d::Unit(k), x[k] - p.scan[k], static_cast<double>(kept) / 10 * p.confidence / total);
      }
    } else if (round < o.icp_rounds / 3) {
      const Eigen::Vector3d nose = t(content.landmarks.nose_tip.cast<double>());
      for (int k = 0; k < 3; ++k) add_row(nose, Eigen::Vector3d::Unit(k), nose[k] - nose_scan[k], static_cast<double>(kept) / 10);
    }
    report.icp_pairs = kept;
    report.icp_rms_mm = std::sqrt(sum2 / static_cast<double>(std::max<size_t>(1, kept)));
    const Eigen::Matrix<double, 7, 1> x = normal_matrix.ldlt().solve(rhs);
    if (!x.allFinite()) return make_error("content fit: the fit is degenerate (the scan is too flat or too small to place the face)");
    const Eigen::Vector3d w = x.head<3>(), d = x.segment<3>(3);
    const double g = 1 + x(6);
    const Eigen::Matrix3d dr = w.norm() > 1e-12 ? Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
    t.scale *= g;
    t.rotation = dr * t.rotation;
    t.translation = g * (dr * (t.translation - centre_of_scan)) + centre_of_scan + d;
    if (!(t.scale >= o.min_scale && t.scale <= o.max_scale)) {
      return make_error(fmt::format("content fit: the fit wants to scale the content by {:.2f}, outside {}..{}; the content does not match this shell", t.scale, o.min_scale, o.max_scale));
    }
  }
  report.scale = t.scale;
  report.scan_from_content = Rigid3d(t.rotation, t.translation);

  // 4: the landmarks' warp: a smooth displacement that takes each placed content landmark
  // onto the scan's, so the painted mouth's corners lie on the shell's and the regions with
  // them. Then the warp along rays from the head's centre: skin onto scan.
  std::optional<PinWarp> pin;
  if (!pins.empty()) {
    std::vector<Eigen::Vector3d> from, to;
    double sum2 = 0;
    for (const Pin& p : pins) {
      from.push_back(t(p.content)), to.push_back(p.scan);
      sum2 += (from.back() - to.back()).squaredNorm();
    }
    report.landmark_rms_mm = std::sqrt(sum2 / static_cast<double>(pins.size()));
    pin = pin_warp(from, to);
  }
  report.landmarks_pinned = pin ? pins.size() : 0;
  const auto place = [&](const Eigen::Vector3f& content_point) {
    const Eigen::Vector3d x = t(content_point.cast<double>());
    return Eigen::Vector3f((pin ? Eigen::Vector3d(x + (*pin)(x)) : x).cast<float>());
  };
  TriangleMesh placed_skin;
  for (const Eigen::Vector3f& p : template_skin.positions) placed_skin.positions.push_back(place(p));
  placed_skin.triangles = template_skin.triangles;
  placed_skin.normals = vertex_normals(placed_skin.positions, placed_skin.triangles);
  auto placed_caster = RayCaster::create(placed_skin);
  if (!placed_caster) return placed_caster.error();
  TriangleMesh scan = surface;
  if (scan.normals.size() != scan.positions.size()) scan.normals = vertex_normals(scan.positions, scan.triangles);
  auto scan_caster = RayCaster::create(scan);
  if (!scan_caster) return scan_caster.error();
  const Eigen::Vector3f centre = t(content.landmarks.centre.cast<double>()).cast<float>();
  // The warp at a placed point: how far the scan is from the content's skin along its ray.
  const auto warp = [&](const Eigen::Vector3f& placed) -> std::optional<Eigen::Vector3f> {
    const Eigen::Vector3f d = placed - centre;
    if (d.norm() < 1e-3f) return std::nullopt;
    const Eigen::Vector3f u = d.normalized();
    const auto on_scan = first_hit(*scan_caster, centre, u), on_skin = first_hit(*placed_caster, centre, u);
    if (!on_scan || !on_skin) return std::nullopt;
    return Eigen::Vector3f(*on_scan - *on_skin);
  };

  // The skin's warp field, filled past the scan's edge by averaging over neighbours.
  const size_t nv = placed_skin.positions.size();
  std::vector<Eigen::Vector3f> field(nv, Eigen::Vector3f::Zero());
  std::vector<char> known(nv, 0);
  for (size_t i = 0; i < nv; ++i) {
    if (auto w = warp(placed_skin.positions[i])) {
      field[i] = *w;
      known[i] = 1;
      ++report.skin_on_scan;
    }
  }
  report.skin_vertices = nv;
  if (report.skin_on_scan == 0) return make_error("content fit: no ray from the head's centre meets the scan");
  std::vector<std::vector<uint32_t>> neighbours(nv);
  for (const Triangle& tri : placed_skin.triangles) {
    for (int a = 0; a < 3; ++a) neighbours[tri[a]].push_back(tri[(a + 1) % 3]), neighbours[tri[a]].push_back(tri[(a + 2) % 3]);
  }
  {
    // Seed the unknown with the mean so that far vertices start near the answer.
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (size_t i = 0; i < nv; ++i) mean += known[i] ? field[i] : Eigen::Vector3f::Zero();
    mean /= static_cast<float>(report.skin_on_scan);
    for (size_t i = 0; i < nv; ++i) {
      if (!known[i]) field[i] = mean;
    }
    for (int round = 0; round < o.fill_rounds; ++round) {
      for (size_t i = 0; i < nv; ++i) {
        if (known[i] || neighbours[i].empty()) continue;
        Eigen::Vector3f s = Eigen::Vector3f::Zero();
        for (uint32_t j : neighbours[i]) s += field[j];
        field[i] = s / static_cast<float>(neighbours[i].size());
      }
    }
  }
  // A point of another part, or a morphed point, takes the warp on its own ray, or else the
  // field at the nearest skin vertex.
  const auto fitted = [&](const Eigen::Vector3f& content_point, const Eigen::Vector3f& fallback) {
    const Eigen::Vector3f placed = place(content_point);
    const auto w = warp(placed);
    return Eigen::Vector3f(placed + (w ? *w : fallback));
  };
  const auto nearest_field = [&](const Eigen::Vector3f& content_point) {
    const ClosestPoint c = skin_caster->closest_point(content_point, std::numeric_limits<float>::infinity());
    if (!c.found) return Eigen::Vector3f(Eigen::Vector3f::Zero());
    const Triangle& tri = template_skin.triangles[c.triangle];
    return field[tri[0]];
  };

  FittedHead out;
  out.content.landmarks.centre = centre;
  for (const ContentPart& part : content.parts) {
    ContentPart f = part;
    const bool is_skin = part.name == kSkinPart;
    std::vector<Eigen::Vector3f> fallback(part.positions.size());
    for (size_t i = 0; i < part.positions.size(); ++i) {
      if (is_skin) {
        fallback[i] = field[i];
        f.positions[i] = placed_skin.positions[i] + field[i];
      } else {
        fallback[i] = nearest_field(part.positions[i]);
        f.positions[i] = fitted(part.positions[i], fallback[i]);
      }
    }
    for (size_t m = 0; m < part.morphs.size(); ++m) {
      for (size_t i = 0; i < part.positions.size(); ++i) {
        const Eigen::Vector3f& delta = part.morphs[m].deltas[i];
        if (delta.isZero()) continue;
        f.morphs[m].deltas[i] = fitted(part.positions[i] + delta, fallback[i]) - f.positions[i];
      }
    }
    out.content.parts.push_back(std::move(f));
  }
  const auto fitted_point = [&](const Eigen::Vector3f& content_point) {
    const Eigen::Vector3f placed = place(content_point);
    const auto w = warp(placed);
    return Eigen::Vector3f(placed + (w ? *w : Eigen::Vector3f::Zero()));
  };
  out.content.landmarks.nose_tip = fitted_point(content.landmarks.nose_tip);
  for (const auto& [name, at] : content.landmarks.face) out.content.landmarks.face[name] = fitted_point(at);
  report.nose_tip_scan = nose_scan;
  out.report = report;
  return out;
}

}  // namespace touchshell::render
