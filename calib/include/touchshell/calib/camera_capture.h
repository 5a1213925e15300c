#pragma once
// Where checkerboard views come from: the live cameras with a jig (the simulated bench, or a
// technician), or folders of photographs taken with real cameras.

#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "touchshell/calib/camera_calibration.h"
#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/checkerboard_jig.h"

namespace touchshell::calib {

struct Progress {
  std::string step;   // what is happening, for people
  double percent = 0; // of the whole job, 0..100
};
using ProgressFn = std::function<void(const Progress&)>;

// Sets each camera's profile for a capture and, when the capture ends however it ends, the
// profile it runs in otherwise (DESIGN.md §6: cameras never on auto; each mode has its own
// fixed exposure and gain). `configs`: the board's cameras, in the cameras' order.
class ProfileLock {
 public:
  ProfileLock(std::span<CameraSource* const> cameras, const std::vector<CameraConfig>& configs, CameraMode restore)
      : cameras_(cameras), configs_(configs), restore_(restore) {}
  ~ProfileLock();
  ProfileLock(const ProfileLock&) = delete;
  ProfileLock& operator=(const ProfileLock&) = delete;
  Status lock(CameraMode mode);

 private:
  std::span<CameraSource* const> cameras_;
  const std::vector<CameraConfig>& configs_;
  CameraMode restore_;
  bool locked_ = false;
};

struct JigCaptureOptions {
  int settle_frames = 1;    // frames dropped after each move: they may predate it
  int frames_per_view = 2;  // frames averaged per view, against noise
  // The board's cameras: their checkerboard profile during the capture, the sensing one
  // after. Empty: the cameras are left as they are.
  std::vector<CameraConfig> profiles;
};

// Shows every pose of the jig and looks for the board in every camera's frame, with the
// checkerboard profile set (and the sensing one back at the end). The cameras must be started. The jig is removed at the end, also on failure. Images in which the board
// is not found whole are left out (they are normal: not every camera sees every pose).
Result<std::vector<CameraObservations>> capture_checkerboard(std::span<CameraSource* const> cameras,
                                                             CheckerboardJig& jig,
                                                             const JigCaptureOptions& options,
                                                             const ProgressFn& progress);

// Photographs: either DIR/<camera>/<view>.(png|jpg) for several cameras — the same file name
// in two camera folders is the same board pose — or DIR/<view>.(png|jpg) for one camera,
// named `single_name`. Cameras are sorted by folder name; camera 0 is the first.
Result<std::vector<CameraObservations>> load_checkerboard_images(const std::filesystem::path& dir,
                                                                 const CheckerboardSpec& spec,
                                                                 const std::string& single_name,
                                                                 const ProgressFn& progress);

}  // namespace touchshell::calib
