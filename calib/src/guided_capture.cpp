#include "touchshell/calib/guided_capture.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <numbers>

namespace touchshell::calib {
namespace {

double distance(const cv::Point2f& a, const cv::Point2f& b) { return std::hypot(a.x - b.x, a.y - b.y); }

cv::Point2f centroid(const std::vector<cv::Point2f>& corners) {
  cv::Point2f sum(0, 0);
  for (const auto& c : corners) sum += c;
  return sum * (1.0f / static_cast<float>(corners.size()));
}

int bin_of(double value, const std::vector<double>& edges) {
  int bin = 0;
  while (bin < static_cast<int>(edges.size()) && value >= edges[static_cast<size_t>(bin)]) ++bin;
  return bin;
}

}  // namespace

Status GuidedCaptureOptions::check() const {
  if (!(still_px > 0) || still_for < 0 || cells_x < 1 || cells_y < 1 || min_views < 1 || !(min_cells >= 0 && min_cells <= 1) ||
      min_tilt_bins < 0 || min_size_bins < 0 || min_pair_views < 1) {
    return make_error("guided capture: options out of range");
  }
  if (min_tilt_bins > static_cast<int>(tilt_edges_deg.size()) + 1 || min_size_bins > static_cast<int>(size_edges.size()) + 1) {
    return make_error("guided capture: more tilt or size bins asked for than there are");
  }
  return {};
}

GuidedCapture::GuidedCapture(std::vector<std::string> cameras, std::vector<ImageSize> sizes, CheckerboardSpec spec, GuidedCaptureOptions options)
    : sizes_(std::move(sizes)), spec_(spec), options_(std::move(options)) {
  for (auto& name : cameras) {
    GuidedCameraProgress p;
    p.name = std::move(name);
    p.coverage = cv::Mat::zeros(options_.cells_y, options_.cells_x, CV_32S);
    cameras_.push_back(std::move(p));
  }
  tilts_.assign(cameras_.size(), std::vector<bool>(options_.tilt_edges_deg.size() + 1, false));
  sizes_seen_.assign(cameras_.size(), std::vector<bool>(options_.size_edges.size() + 1, false));
  motion_.resize(cameras_.size());
  pairs_.assign(cameras_.size() * cameras_.size(), 0);
  poses_.resize(cameras_.size());
}

int GuidedCapture::cell_of(size_t camera, const cv::Point2f& p) const {
  const ImageSize s = sizes_.at(camera);
  const int x = std::clamp(static_cast<int>(p.x * options_.cells_x / s.width), 0, options_.cells_x - 1);
  const int y = std::clamp(static_cast<int>(p.y * options_.cells_y / s.height), 0, options_.cells_y - 1);
  return y * options_.cells_x + x;
}

// The tilt from the foreshortening of the board's outline: turning the board by an angle
// shortens its extent across that axis by the angle's cosine, so the seen width-to-height
// ratio against the board's own gives it (an in-plane rotation changes neither). A proxy that
// needs no intrinsics; the calibration itself measures the true poses. Signed: positive when
// the width is the shorter (turned about the board's vertical), negative for its horizontal.
// A ChArUco board seen in part: its outline where the homography from the corners found puts
// it, so that a board half out of the image counts at its true distance and tilt.
GuidedCapture::Pose GuidedCapture::pose_of(size_t camera, const BoardCorners& c) const {
  const int nx = spec_.inner_x(), ny = spec_.inner_y();
  cv::Point2f p00, p10, p01, p11;
  if (c.ids.empty()) {
    p00 = c[0];
    p10 = c[static_cast<size_t>(nx - 1)];
    p01 = c[static_cast<size_t>((ny - 1) * nx)];
    p11 = c.points.back();
  } else {
    std::vector<cv::Point2f> on_board;
    for (int id : c.ids) on_board.emplace_back(static_cast<float>(id % nx), static_cast<float>(id / nx));
    const cv::Mat h = cv::findHomography(on_board, c.points);
    const std::vector<cv::Point2f> outline = {{0, 0}, {static_cast<float>(nx - 1), 0}, {0, static_cast<float>(ny - 1)},
                                              {static_cast<float>(nx - 1), static_cast<float>(ny - 1)}};
    std::vector<cv::Point2f> seen = outline;
    if (!h.empty()) cv::perspectiveTransform(outline, seen, h);
    p00 = seen[0];
    p10 = seen[1];
    p01 = seen[2];
    p11 = seen[3];
  }
  const double width = (distance(p00, p10) + distance(p01, p11)) / 2;
  const double height = (distance(p00, p01) + distance(p10, p11)) / 2;
  const double seen = width / std::max(1e-6, height);
  const double own = static_cast<double>(nx - 1) / std::max(1, ny - 1);
  const double ratio = std::min(seen / own, own / seen);
  Pose pose;
  pose.tilt_deg = std::acos(std::clamp(ratio, 0.0, 1.0)) * 180.0 / std::numbers::pi * (seen < own ? 1 : -1);
  const ImageSize s = sizes_.at(camera);
  const std::vector<cv::Point2f> outline = {p00, p10, p11, p01};
  pose.extent = std::sqrt(std::abs(cv::contourArea(outline))) / std::hypot(s.width, s.height);
  pose.centroid = centroid(c.points);
  pose.turn_deg = std::atan2(p10.y - p00.y, p10.x - p00.x) * 180.0 / std::numbers::pi;
  return pose;
}

int GuidedCapture::tilt_bin(const Pose& pose) const { return bin_of(std::abs(pose.tilt_deg), options_.tilt_edges_deg); }
int GuidedCapture::size_bin(const Pose& pose) const { return bin_of(pose.extent, options_.size_edges); }

bool GuidedCapture::adds_coverage(size_t camera, const BoardCorners& corners) const {
  const GuidedCameraProgress& p = cameras_[camera];
  for (const auto& c : corners.points) {
    if (p.coverage.at<int32_t>(cell_of(camera, c)) == 0) return true;
  }
  const Pose here = pose_of(camera, corners);
  if (!tilts_[camera][static_cast<size_t>(tilt_bin(here))]) return true;
  if (!sizes_seen_[camera][static_cast<size_t>(size_bin(here))]) return true;
  // Short of views: a pose unlike every kept one counts too: elsewhere in the image, tilted
  // another way, nearer or farther, or turned in the board's plane.
  if (p.views < options_.min_views) {
    const double far = 0.1 * std::hypot(sizes_[camera].width, sizes_[camera].height);
    const auto unlike = [&](const Pose& kept) {
      const double turn = std::abs(std::remainder(here.turn_deg - kept.turn_deg, 360.0));
      return distance(kept.centroid, here.centroid) >= far || std::abs(here.tilt_deg - kept.tilt_deg) >= 8 ||
             std::abs(here.extent - kept.extent) >= 0.2 * kept.extent || turn >= 10;
    };
    return std::all_of(poses_[camera].begin(), poses_[camera].end(), unlike);
  }
  return false;
}

void GuidedCapture::Motion::add(const BoardCorners& corners) {
  for (size_t k = 0; k < corners.size(); ++k) {
    const auto id = static_cast<size_t>(corners.id(k));
    if (id >= sum.size()) continue;
    sum[id] += corners[k];
    ++found[id];
  }
  ++still_frames;
}

bool GuidedCapture::well_formed(const BoardCorners& s) const {
  const auto corners = static_cast<size_t>(spec_.corner_count());
  if (!spec_.charuco()) return s.ids.empty() && s.size() == corners;
  return s.ids.size() == s.size() &&
         std::all_of(s.ids.begin(), s.ids.end(), [&](int id) { return id >= 0 && static_cast<size_t>(id) < corners; });
}

bool GuidedCapture::shared(const Sighting& a, const Sighting& b) const {
  if (!a || !b) return false;
  if (a->ids.empty() && b->ids.empty()) return true;  // whole checkerboards
  size_t common = 0;
  for (int id : a->ids) common += std::count(b->ids.begin(), b->ids.end(), id);
  return common >= kMinCharucoCorners;
}

void GuidedCapture::add(size_t camera, const BoardCorners& corners) {
  GuidedCameraProgress& p = cameras_[camera];
  ++p.views;
  std::vector<int> touched;
  for (const auto& c : corners.points) touched.push_back(cell_of(camera, c));
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  for (int cell : touched) ++p.coverage.at<int32_t>(cell);
  p.cells = static_cast<double>(cv::countNonZero(p.coverage)) / static_cast<double>(p.coverage.total());
  const Pose pose = pose_of(camera, corners);
  tilts_[camera][static_cast<size_t>(tilt_bin(pose))] = true;
  sizes_seen_[camera][static_cast<size_t>(size_bin(pose))] = true;
  p.tilt_bins = static_cast<int>(std::count(tilts_[camera].begin(), tilts_[camera].end(), true));
  p.size_bins = static_cast<int>(std::count(sizes_seen_[camera].begin(), sizes_seen_[camera].end(), true));
  poses_[camera].push_back(pose);
}

GuidedDecision GuidedCapture::observe(Nanoseconds t, const std::vector<Sighting>& sightings) {
  GuidedDecision d;
  const size_t n = cameras_.size();
  d.in_view.assign(n, false);
  if (sightings.size() != n) {
    d.why = fmt::format("{} sightings for {} cameras", sightings.size(), n);
    return d;
  }
  const size_t corners_per_board = static_cast<size_t>(spec_.corner_count());
  bool any = false, all_still = true;
  for (size_t c = 0; c < n; ++c) {
    Motion& m = motion_[c];
    const Sighting& s = sightings[c];
    if (!s || !well_formed(*s)) {
      m = Motion{};
      continue;
    }
    d.in_view[c] = any = true;
    // Still: no corner found in both this frame and the last moved far (a ChArUco board's
    // must share enough corners: one found or lost at an edge does not break the stillness).
    double moved = std::numeric_limits<double>::infinity();
    size_t common = 0;
    if (!m.last.points.empty()) {
      std::vector<const cv::Point2f*> before(corners_per_board, nullptr);
      for (size_t k = 0; k < m.last.size(); ++k) before[static_cast<size_t>(m.last.id(k))] = &m.last[k];
      double most = 0;
      for (size_t k = 0; k < s->size(); ++k) {
        const auto id = static_cast<size_t>(s->id(k));
        if (id >= corners_per_board || before[id] == nullptr) continue;
        most = std::max(most, distance((*s)[k], *before[id]));
        ++common;
      }
      const bool enough = spec_.charuco() ? common >= kMinCharucoCorners : common == corners_per_board;
      if (enough) moved = most;
    }
    if (moved < options_.still_px) {
      if (m.still_since < 0) {
        m.still_since = m.last_t;
        m.sum.assign(corners_per_board, cv::Point2f(0, 0));
        m.found.assign(corners_per_board, 0);
        m.still_frames = 0;
        m.add(m.last);
      }
      m.add(*s);
    } else {
      m.still_since = -1;
      m.still_frames = 0;
      kept_this_stillness_ = false;  // it moved: the next still pose is a new one
    }
    m.last = *s;
    m.last_t = t;
    all_still = all_still && m.still_since >= 0 && t - m.still_since >= options_.still_for;
  }
  if (!any) {
    d.why = spec_.charuco() ? "no camera sees the board" : "no camera sees the whole board";
    return d;
  }
  if (!all_still) {
    d.why = "the board is moving: hold it still";
    return d;
  }
  if (kept_this_stillness_) {
    d.why = "kept already: move the board to a new pose";
    return d;
  }
  // What would be kept: each corner's mean over the still frames, of the corners found in
  // all of them (all of a checkerboard's).
  std::vector<Sighting> kept(n);
  for (size_t c = 0; c < n; ++c) {
    if (!d.in_view[c]) continue;
    const Motion& m = motion_[c];
    BoardCorners view;
    for (size_t id = 0; id < m.sum.size(); ++id) {
      if (m.found[id] != m.still_frames) continue;
      view.points.push_back(m.sum[id] * (1.0f / static_cast<float>(m.still_frames)));
      if (spec_.charuco()) view.ids.push_back(static_cast<int>(id));
    }
    if (spec_.charuco() && view.size() < kMinCharucoCorners) continue;
    kept[c] = std::move(view);
  }
  std::vector<std::string> adds;
  for (size_t c = 0; c < n; ++c) {
    if (kept[c] && adds_coverage(c, *kept[c])) adds.push_back(cameras_[c].name);
  }
  bool pair_needed = false;
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      if (shared(kept[a], kept[b]) && pairs_[a * n + b] < options_.min_pair_views) pair_needed = true;
    }
  }
  if (adds.empty() && !pair_needed) {
    d.why = "adds nothing new: move the board where the cameras have not seen it";
    return d;
  }
  for (size_t c = 0; c < n; ++c) {
    if (kept[c]) add(c, *kept[c]);
  }
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = 0; b < n; ++b) {
      if (a != b && shared(kept[a], kept[b])) ++pairs_[a * n + b];
    }
  }
  views_.push_back(std::move(kept));
  kept_this_stillness_ = true;
  d.kept = true;
  d.why = adds.empty() ? "kept: a view the cameras share" : fmt::format("kept: new coverage for {}", fmt::join(adds, ", "));
  return d;
}

std::vector<CameraObservations> GuidedCapture::observations() const {
  std::vector<CameraObservations> out;
  for (size_t c = 0; c < cameras_.size(); ++c) {
    CameraObservations o{cameras_[c].name, sizes_[c], {}};
    for (size_t v = 0; v < views_.size(); ++v) {
      if (views_[v][c]) o.views.push_back({static_cast<int>(v), views_[v][c]->points, views_[v][c]->ids});
    }
    out.push_back(std::move(o));
  }
  return out;
}

bool GuidedCapture::linked_to_camera0(size_t camera) const {
  const size_t n = cameras_.size();
  std::vector<bool> seen(n, false);
  std::deque<size_t> queue = {0};
  seen[0] = true;
  while (!queue.empty()) {
    const size_t a = queue.front();
    queue.pop_front();
    for (size_t b = 0; b < n; ++b) {
      if (!seen[b] && pairs_[a * n + b] >= options_.min_pair_views) {
        seen[b] = true;
        queue.push_back(b);
      }
    }
  }
  return seen[camera];
}

std::vector<std::string> GuidedCapture::not_done() const {
  std::vector<std::string> out;
  for (size_t c = 0; c < cameras_.size(); ++c) {
    const GuidedCameraProgress& p = cameras_[c];
    if (p.views < options_.min_views) out.push_back(fmt::format("camera {}: {} views of the {} needed", p.name, p.views, options_.min_views));
    if (p.cells < options_.min_cells) {
      out.push_back(fmt::format("camera {}: the views cover {:.0f} % of its image ({:.0f} % needed): move the board toward its "
                                "edges and corners",
                                p.name, 100 * p.cells, 100 * options_.min_cells));
    }
    if (p.tilt_bins < options_.min_tilt_bins) {
      out.push_back(fmt::format("camera {}: {} of the {} tilt ranges: tilt the board more", p.name, p.tilt_bins, options_.min_tilt_bins));
    }
    if (p.size_bins < options_.min_size_bins) {
      out.push_back(fmt::format("camera {}: {} of the {} distance ranges: bring the board nearer, then farther", p.name, p.size_bins,
                                options_.min_size_bins));
    }
    if (p.views >= options_.min_views && options_.max_rms_px > 0) {
      if (p.rms_px < 0) {
        out.push_back(fmt::format("camera {}: its RMS is not known yet", p.name));
      } else if (p.rms_px > options_.max_rms_px) {
        out.push_back(fmt::format("camera {}: RMS {:.2f} px, over {:.2f} px: hold the board stiller and flat, light it evenly, check "
                                  "the focus",
                                  p.name, p.rms_px, options_.max_rms_px));
      }
    }
    if (c > 0 && !linked_to_camera0(c)) {
      out.push_back(fmt::format("camera {} shares too few views with the others ({} needed with one of them): hold the board where "
                                "it and another camera both see it{}",
                                p.name, options_.min_pair_views, spec_.charuco() ? "" : " whole"));
    }
  }
  return out;
}

}  // namespace touchshell::calib
