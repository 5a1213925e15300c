#include "touchshell/calib/live_capture.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <future>

#include "touchshell/calib/camera_capture.h"
#include "touchshell/core/log.h"

namespace touchshell::calib {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("calib");
  return l;
}

struct Looked {
  Result<Frame> frame = make_error("not captured");
  Sighting corners;
};

// The next frame of one camera and the board's corners in it, on a thread of its own: the
// cameras are read and searched at once.
Looked look(CameraSource& camera, const CheckerboardSpec& spec) {
  Looked out;
  out.frame = camera.next_frame();
  if (out.frame) out.corners = detect_board(out.frame->image, spec, /*quick_reject=*/true);
  return out;
}

// A camera's RMS on its kept views, once it has enough of them to solve; -1 before.
double intrinsic_rms(const CameraObservations& observations, const CheckerboardSpec& spec) {
  CameraCalibrationOptions options;
  if (static_cast<int>(observations.views.size()) < options.min_views) return -1;
  auto solved = calibrate_intrinsics(observations, spec, options);
  return solved ? solved->rms_px : -1;
}

}  // namespace

Status LiveCaptureOptions::check() const {
  if (auto s = guide.check(); !s) return s;
  if (!(analysis_hz > 0 && analysis_hz <= 1000) || timeout <= 0) return make_error("live capture: options out of range");
  return {};
}

Result<LiveCaptureResult> capture_live(std::span<CameraSource* const> cameras, Clock& clock, const CheckerboardSpec& spec,
                                       const LiveCaptureOptions& options, const LiveFn& on_frame_set,
                                       const std::atomic<bool>* stop) {
  if (auto s = options.check(); !s) return s.error();
  if (cameras.empty()) return make_error("live capture: no cameras");
  if (auto s = check(spec); !s) return make_error("live capture: " + s.error().message);
  ProfileLock profiles(cameras, options.profiles, CameraMode::sensing);
  if (!options.profiles.empty()) {
    if (auto s = profiles.lock(CameraMode::checkerboard); !s) return s.error();
  }
  std::vector<std::string> names;
  std::vector<ImageSize> sizes;
  for (CameraSource* c : cameras) {
    names.push_back(c->name());
    sizes.push_back(c->size());
  }
  GuidedCapture capture(names, sizes, spec, options.guide);
  LiveCaptureResult result;
  const Nanoseconds period = period_of(options.analysis_hz);
  const Nanoseconds start = clock.now();
  Nanoseconds next = start;
  logger().info("live camera calibration: {} cameras, {}, frame sets at {:.0f} Hz", cameras.size(), describe(spec),
                options.analysis_hz);
  while (true) {
    if (stop != nullptr && stop->load()) {
      result.stopped = true;
      break;
    }
    if (clock.now() - start > options.timeout) break;
    clock.sleep_until(next);
    next = std::max(next + period, clock.now());  // slower than the pace: the next set at once

    std::vector<std::future<Looked>> looking;
    for (CameraSource* c : cameras) looking.push_back(std::async(std::launch::async, look, std::ref(*c), std::cref(spec)));
    LiveFrameSet set;
    std::optional<Error> failed;
    for (auto& f : looking) {
      Looked l = f.get();
      if (!l.frame) {
        if (!failed) failed = l.frame.error();
        set.images.emplace_back();
        set.times.push_back(0);
      } else {
        set.t = std::max(set.t, l.frame->timestamp);
        set.times.push_back(l.frame->timestamp);
        set.images.push_back(std::move(l.frame->image));
      }
      set.sightings.push_back(std::move(l.corners));
    }
    if (failed) return *failed;
    set.decision = capture.observe(set.t, set.sightings);
    ++result.frame_sets;
    if (set.decision.kept) {
      result.view_times.push_back(set.t);
      const std::vector<CameraObservations> so_far = capture.observations();
      for (size_t c = 0; c < cameras.size(); ++c) {
        if (set.decision.in_view[c]) capture.set_rms(c, intrinsic_rms(so_far[c], spec));
      }
      logger().info("live camera calibration: view {} {}", result.view_times.size(), set.decision.why);
    }
    if (on_frame_set) on_frame_set(set, capture);
    if (capture.not_done().empty()) break;
  }
  result.observations = capture.observations();
  result.not_done = capture.not_done();
  return result;
}

cv::Mat draw_live_view(const LiveFrameSet& set, const GuidedCapture& capture, const GuidedCaptureOptions& options) {
  const auto& progress = capture.progress();
  const size_t n = progress.size();
  const int tile_w = 640, tile_h = 480, band = 28;
  const int columns = n == 1 ? 1 : 2;
  const int rows = static_cast<int>((n + 1) / static_cast<size_t>(columns));
  const std::vector<std::string> reasons = capture.not_done();
  const int footer = 3 * band;
  cv::Mat out(rows * (tile_h + band) + footer, columns * tile_w, CV_8UC3, cv::Scalar(32, 32, 32));
  const cv::Scalar green(80, 220, 80), yellow(60, 220, 240), white(235, 235, 235), grey(150, 150, 150);
  for (size_t c = 0; c < n; ++c) {
    const int x0 = static_cast<int>(c % static_cast<size_t>(columns)) * tile_w;
    const int y0 = static_cast<int>(c / static_cast<size_t>(columns)) * (tile_h + band);
    cv::Mat tile = out(cv::Rect(x0, y0 + band, tile_w, tile_h));
    const GuidedCameraProgress& p = progress[c];
    double scale = 1;
    if (c < set.images.size() && !set.images[c].empty()) {
      cv::Mat bgr;
      cv::cvtColor(set.images[c], bgr, cv::COLOR_GRAY2BGR);
      scale = std::min(static_cast<double>(tile_w) / bgr.cols, static_cast<double>(tile_h) / bgr.rows);
      cv::resize(bgr, bgr, cv::Size(), scale, scale, cv::INTER_AREA);
      bgr.copyTo(tile(cv::Rect(0, 0, bgr.cols, bgr.rows)));
    }
    // The coverage grid: blue, deeper with each view that touched the cell.
    const int cw = tile_w / options.cells_x, ch = tile_h / options.cells_y;
    for (int gy = 0; gy < options.cells_y; ++gy) {
      for (int gx = 0; gx < options.cells_x; ++gx) {
        const cv::Rect cell(gx * cw, gy * ch, cw, ch);
        const int views = p.coverage.empty() ? 0 : p.coverage.at<int32_t>(gy, gx);
        if (views > 0) {
          cv::Mat roi = tile(cell);
          cv::Mat tint(roi.size(), roi.type(), cv::Scalar(200, 110, 40));
          cv::addWeighted(roi, 1.0, tint, std::min(0.35, 0.06 * views), 0, roi);
        }
        cv::rectangle(tile, cell, grey, 1);
      }
    }
    if (c < set.sightings.size() && set.sightings[c]) {
      // The corners joined along each row of the board, as OpenCV's own drawing does: a
      // wrong order shows. A ChArUco board's are joined only where neighbours were both found.
      const cv::Scalar colour = set.decision.kept ? green : yellow;
      const BoardCorners& corners = *set.sightings[c];
      const int row_length = std::max(1, capture.spec().inner_x());
      for (size_t k = 0; k < corners.size(); ++k) {
        cv::circle(tile, corners[k] * scale, 4, colour, 2, cv::LINE_AA);
        const bool neighbours = k > 0 && corners.id(k) == corners.id(k - 1) + 1 && corners.id(k) % row_length != 0;
        if (neighbours || (k > 0 && corners.ids.empty())) {
          cv::line(tile, corners[k - 1] * scale, corners[k] * scale, colour, 1, cv::LINE_AA);
        }
      }
    }
    std::string rms = p.rms_px < 0 ? "RMS -" : fmt::format("RMS {:.2f} px", p.rms_px);
    const std::string line = fmt::format("{}  {} views  {:.0f} % of the image  tilts {}/{}  distances {}/{}  {}", p.name, p.views,
                                         100 * p.cells, p.tilt_bins, options.tilt_edges_deg.size() + 1, p.size_bins,
                                         options.size_edges.size() + 1, rms);
    cv::putText(out, line, cv::Point(x0 + 8, y0 + 19), cv::FONT_HERSHEY_SIMPLEX, 0.5, white, 1, cv::LINE_AA);
  }
  const int fy = rows * (tile_h + band);
  cv::putText(out, set.decision.why, cv::Point(8, fy + 20), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              set.decision.kept ? green : white, 1, cv::LINE_AA);
  const std::string status = reasons.empty() ? std::string("done: every gate passed")
                                             : fmt::format("not done ({} to go): {}", reasons.size(), reasons.front());
  cv::putText(out, status, cv::Point(8, fy + 20 + band), cv::FONT_HERSHEY_SIMPLEX, 0.5, reasons.empty() ? green : yellow, 1,
              cv::LINE_AA);
  if (reasons.size() > 1) {
    cv::putText(out, reasons[1], cv::Point(8, fy + 20 + 2 * band), cv::FONT_HERSHEY_SIMPLEX, 0.5, grey, 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace touchshell::calib
