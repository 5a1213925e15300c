#pragma once
// The guided camera calibration, live (#19 item 3): someone moves a printed checkerboard in
// front of the cameras; frame sets are taken from every camera at a steady pace, the board's
// corners are looked for in each, GuidedCapture decides which to keep, and each camera's
// intrinsic RMS is worked out as its views come in, until every gate passes (or the time is
// up, with the reasons). The live view, a picture of each camera's frame with the corners
// drawn and the coverage so far, is for the terminal's user, the panel and the docs.

#include <opencv2/core.hpp>

#include <atomic>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "touchshell/calib/camera_calibration.h"
#include "touchshell/calib/guided_capture.h"
#include "touchshell/core/board.h"
#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/clock.h"

namespace touchshell::calib {

struct LiveCaptureOptions {
  GuidedCaptureOptions guide;
  // Frame sets analysed per second, at most: enough to see the board held still for
  // guide.still_for (three or more frames); the cameras' other frames are not looked at.
  double analysis_hz = 10;
  Nanoseconds timeout = 600 * kNanosecondsPerSecond;  // on the cameras' clock: not done by then fails
  // The board's cameras: their checkerboard profile during the capture, the sensing one
  // after. Empty: the cameras are left as they are.
  std::vector<CameraConfig> profiles;
  Status check() const;
};

// One analysed frame set, as the live view shows it.
struct LiveFrameSet {
  Nanoseconds t = 0;            // the latest frame's timestamp
  std::vector<Nanoseconds> times;  // per camera, its frame's timestamp
  std::vector<cv::Mat> images;  // per camera, CV_8UC1
  std::vector<Sighting> sightings;
  GuidedDecision decision;
};

// After each frame set: the set, and the capture's state (progress, RMS, pairs, not_done).
using LiveFn = std::function<void(const LiveFrameSet&, const GuidedCapture&)>;

struct LiveCaptureResult {
  std::vector<CameraObservations> observations;  // the kept views, per camera
  std::vector<Nanoseconds> view_times;           // when each view was kept
  std::vector<std::string> not_done;             // empty: every gate passed
  int frame_sets = 0;                            // analysed
  bool stopped = false;                          // `stop` was set before the gates passed
};

// Runs until the gates pass, `stop` is set or the timeout; the cameras must be started. An
// error is for a camera that fails or options that make no sense; the gates not passing
// is a result (not_done says why).
Result<LiveCaptureResult> capture_live(std::span<CameraSource* const> cameras, Clock& clock, const CheckerboardSpec& spec,
                                       const LiveCaptureOptions& options, const LiveFn& on_frame_set,
                                       const std::atomic<bool>* stop = nullptr);

// The live view: one tile per camera, side by side in rows of two, each its frame with the
// corners drawn (green: kept now; yellow: seen whole; none when not seen), the coverage
// grid tinted by how many views touched each cell, and a line with its views, RMS, tilt
// and distance ranges; below, the decision and the first reason not to stop. BGR.
cv::Mat draw_live_view(const LiveFrameSet& set, const GuidedCapture& capture, const GuidedCaptureOptions& options);

}  // namespace touchshell::calib
