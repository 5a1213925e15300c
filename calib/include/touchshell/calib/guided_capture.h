#pragma once
// The decisions of a guided camera calibration, as a person moves a printed board in front
// of the cameras (#19 item 3): which frame sets to keep as views, how much of each camera's
// image, tilt and distance range the kept views cover, which pairs of cameras have seen the
// board together (their relative pose needs that), and whether the capture may stop, with
// the reasons when it may not. Pure: corners and times in, decisions out; the live capture,
// the CLI and the panel are built on it (live_capture.h).
//
// A frame set is kept when every camera that sees the board has seen it still (no corner
// moving more than `still_px` between frames) for `still_for`, and the view adds
// something: an image cell, a tilt or distance bin a camera had not covered, or a view
// shared by a pair that has too few. A kept view's corners are their mean over the frames
// the board was still in (the noise falls by the square root of their number).

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "touchshell/calib/camera_calibration.h"
#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"
#include "touchshell/devices/checkerboard_jig.h"
#include "touchshell/devices/clock.h"

namespace touchshell::calib {

struct GuidedCaptureOptions {
  double still_px = 0.5;                  // corner motion between frames under this...
  Nanoseconds still_for = 300'000'000;    // ...for this long: the board is still
  int cells_x = 4, cells_y = 3;           // the image area's coverage grid
  std::vector<double> tilt_edges_deg = {15, 30};  // tilt bins: under 15, 15-30, over 30
  std::vector<double> size_edges = {0.25, 0.45};  // distance bins by the board's extent / the image's diagonal
  // Gates for "done", per camera: views, the fraction of cells covered, tilt and size bins.
  int min_views = 15;
  double min_cells = 0.6;
  int min_tilt_bins = 2, min_size_bins = 2;
  int min_pair_views = 3;  // views seen together, for a pair that links a camera to the others
  double max_rms_px = 0.5;  // a camera's intrinsic RMS (set_rms) over this holds "done" back
  Status check() const;
};

// One camera's corners in one frame set: a checkerboard's inner corners in row order, a
// ChArUco board's with their numbers; nullopt when it does not see the board (a checkerboard:
// the whole board).
using Sighting = std::optional<BoardCorners>;

struct GuidedCameraProgress {
  std::string name;
  int views = 0;
  double cells = 0;  // fraction of the coverage grid's cells some view has touched
  int tilt_bins = 0, size_bins = 0;
  double rms_px = -1;  // of its intrinsic calibration on the kept views; -1: not known yet
  cv::Mat coverage;  // CV_32S, cells_y x cells_x: views touching each cell
};

struct GuidedDecision {
  bool kept = false;
  std::vector<bool> in_view;  // per camera: sees the board now (a checkerboard: whole)
  std::string why;            // for people: "moving", "adds nothing new", "kept: ..."
};

class GuidedCapture {
 public:
  GuidedCapture(std::vector<std::string> cameras, std::vector<ImageSize> sizes, CheckerboardSpec spec, GuidedCaptureOptions options = {});

  // One frame set at time `t`, one sighting per camera.
  GuidedDecision observe(Nanoseconds t, const std::vector<Sighting>& sightings);

  const std::vector<GuidedCameraProgress>& progress() const { return cameras_; }
  const CheckerboardSpec& spec() const { return spec_; }
  // Views that cameras a and b saw together.
  int pair_views(size_t a, size_t b) const { return pairs_.at(a * cameras_.size() + b); }
  // The kept views: per view, each camera's corners (nullopt where it did not see the board).
  const std::vector<std::vector<Sighting>>& views() const { return views_; }
  // The same as calibration takes them: per camera, its views numbered in the order kept.
  std::vector<CameraObservations> observations() const;
  // A camera's RMS after calibrating it on the kept views (the live capture computes it).
  void set_rms(size_t camera, double rms_px) { cameras_.at(camera).rms_px = rms_px; }
  // Empty when the capture may stop; else one line per unmet gate, for people.
  std::vector<std::string> not_done() const;

 private:
  struct Motion {
    BoardCorners last;              // the corners in the camera's last frame
    Nanoseconds last_t = 0;
    Nanoseconds still_since = -1;   // since when they have moved less than still_px; -1: moving
    // Over the still frames, by corner id: the corners summed, and in how many frames each
    // was found (a ChArUco corner at an image edge comes and goes with the noise).
    std::vector<cv::Point2f> sum;
    std::vector<int> found;
    int still_frames = 0;
    void add(const BoardCorners& corners);
  };
  // How a view lies in a camera's image, from its corners alone.
  struct Pose {
    cv::Point2f centroid;
    double tilt_deg = 0;  // from the foreshortening; the sign tells about which board axis
    double extent = 0;    // the board's size / the image's diagonal
    double turn_deg = 0;  // in the image plane
  };
  Pose pose_of(size_t camera, const BoardCorners& corners) const;
  bool adds_coverage(size_t camera, const BoardCorners& corners) const;
  void add(size_t camera, const BoardCorners& corners);
  // A sighting of this board: a checkerboard's every corner, or a ChArUco board's corners
  // each with an id of the board (anything else is taken as not seeing the board).
  bool well_formed(const BoardCorners& sighting) const;
  // Enough corners shared by two cameras' sightings for their relative pose.
  bool shared(const Sighting& a, const Sighting& b) const;
  int cell_of(size_t camera, const cv::Point2f& p) const;
  int tilt_bin(const Pose& pose) const;
  int size_bin(const Pose& pose) const;
  bool linked_to_camera0(size_t camera) const;

  std::vector<ImageSize> sizes_;
  CheckerboardSpec spec_;
  GuidedCaptureOptions options_;
  std::vector<GuidedCameraProgress> cameras_;
  std::vector<std::vector<bool>> tilts_, sizes_seen_;
  std::vector<Motion> motion_;
  std::vector<int> pairs_;  // row-major, cameras x cameras
  std::vector<std::vector<Pose>> poses_;  // per camera, each kept view's
  std::vector<std::vector<Sighting>> views_;
  bool kept_this_stillness_ = false;  // a view was kept since the board last moved
};

}  // namespace touchshell::calib
