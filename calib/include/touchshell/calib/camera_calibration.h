#pragma once
// Camera calibration from views of a printed board (a checkerboard, or a ChArUco board, whose
// corners are known by number and count also when the board is seen in part): intrinsics per
// camera, then the poses of all cameras in GFX3 (camera 0's frame), from stereo pairs chained
// over the cameras and refined jointly. Pure functions over corner observations; no I/O.

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "touchshell/core/camera_model.h"
#include "touchshell/core/result.h"
#include "touchshell/core/rigid_transform.h"
#include "touchshell/devices/checkerboard_jig.h"

namespace touchshell::calib {

// The board's inner corners found in one image. A checkerboard's are all of them, in OpenCV's
// order (row by row); a ChArUco board's are those its markers located, each with its number:
// its index in that same row-by-row order of the board's inner corners.
struct BoardCorners {
  std::vector<cv::Point2f> points;
  std::vector<int> ids;  // empty: every corner, in order
  BoardCorners() = default;
  BoardCorners(std::vector<cv::Point2f> p, std::vector<int> i = {}) : points(std::move(p)), ids(std::move(i)) {}  // NOLINT: a checkerboard's corners are a BoardCorners
  size_t size() const { return points.size(); }
  int id(size_t k) const { return ids.empty() ? static_cast<int>(k) : ids[k]; }
  const cv::Point2f& operator[](size_t k) const { return points[k]; }
};

// The board in one image of one camera.
struct CornerView {
  int view = 0;  // which board pose; views with the same number are the same pose in every camera
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;  // as BoardCorners': empty, every corner in order
  int id(size_t k) const { return ids.empty() ? static_cast<int>(k) : ids[k]; }
};

struct CameraObservations {
  std::string name;
  ImageSize size;
  std::vector<CornerView> views;  // only the views where the board was found
};

struct CameraCalibrationOptions {
  // A view whose RMS after the first solve exceeds both this and 3x the median is dropped,
  // and the camera solved again without it (a blurred or misdetected board).
  double max_view_rms_px = 0.5;
  int min_views = 5;               // fewer usable views: the camera fails
  bool fix_k3 = false;             // k3 over-fits narrow lenses; free by default
  int min_common_views = 3;        // a camera pair needs this many shared views
  int max_iterations = 100;        // of the joint refinement
  Status check() const;
};

struct ViewReport {
  int view = 0;
  double rms_px = 0;
  bool used = true;
  std::string reason;  // why it was dropped
};

struct PairReport {
  size_t camera_a = 0, camera_b = 0;
  int common_views = 0;
  double rms_px = 0;  // stereo reprojection RMS
};

struct CalibratedCamera {
  std::string name;
  CameraModel model;
  double rms_px = 0;               // of its own intrinsic calibration
  std::vector<ViewReport> views;
  Rigid3d camera_from_gfx3;        // camera 0: identity
  double joint_rms_px = 0;         // its observations' RMS after the joint refinement
};

struct CameraRigCalibration {
  std::vector<CalibratedCamera> cameras;
  std::vector<PairReport> pairs;
  double joint_rms_px = 0;  // every observation of every camera after the joint refinement
  std::vector<std::string> failures;  // empty when every camera was calibrated and placed
  bool ok() const { return failures.empty(); }
};

// The board's inner corners in board coordinates (z = 0), in OpenCV's order: a corner's id
// is its index here.
std::vector<cv::Point3f> board_points(const CheckerboardSpec& spec);

// A ChArUco view needs this many corners, over two rows and two columns at least (fewer
// cannot place the board; a line of corners cannot tell its tilt).
inline constexpr size_t kMinCharucoCorners = 8;

// Finds a checkerboard's inner corners with sub-pixel refinement; empty when the whole board
// is not visible. `quick_reject`: a fast check first, for live frames, most of which have no
// whole board in them (it costs nothing when the board is there).
std::optional<std::vector<cv::Point2f>> detect_corners(const cv::Mat& grey, const CheckerboardSpec& spec, bool quick_reject = false);

// A ChArUco board's corners without those that do not lie where the homography of their
// found neighbours (the 3 x 3 around each) puts them, by more than 1 px: OpenCV refines
// them in windows a few pixels wide, and now and then one settles away. Worst first, then
// the rest looked at again. Corners with fewer than five neighbours found are kept.
BoardCorners drop_stray_corners(const BoardCorners& found, const CheckerboardSpec& spec);

// Either board: a checkerboard seen whole (detect_corners), or a ChArUco board's corners
// located by its markers (OpenCV's aruco), refined to sub-pixel by OpenCV, strays dropped
// (drop_stray_corners), at least kMinCharucoCorners of them over two rows and two columns.
// Empty when the board is not found.
std::optional<BoardCorners> detect_board(const cv::Mat& grey, const CheckerboardSpec& spec, bool quick_reject = false);

// Intrinsics of one camera (with view rejection), and the board pose of each used view.
struct IntrinsicsResult {
  CameraModel model;
  double rms_px = 0;
  std::vector<ViewReport> views;
  std::vector<std::pair<int, Rigid3d>> camera_from_board;  // per used view
};
Result<IntrinsicsResult> calibrate_intrinsics(const CameraObservations& observations,
                                              const CheckerboardSpec& spec,
                                              const CameraCalibrationOptions& options);

// Everything: intrinsics, pairs, global poses with camera 0 as the origin, joint refinement.
// A camera that cannot be calibrated or placed is reported in `failures`, not as an error;
// the error is for inputs that make no sense (no cameras, bad options).
Result<CameraRigCalibration> calibrate_cameras(const std::vector<CameraObservations>& cameras,
                                               const CheckerboardSpec& spec,
                                               const CameraCalibrationOptions& options);

}  // namespace touchshell::calib
