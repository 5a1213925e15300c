#include "touchshell/calib/camera_capture.h"

#include "captures.h"
#include "touchshell/core/log.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace touchshell::calib {
namespace {

// Removes the jig when the capture ends, however it ends.
struct JigGuard {
  CheckerboardJig& jig;
  ~JigGuard() { (void)jig.remove(); }
};

}  // namespace

ProfileLock::~ProfileLock() {
  if (!locked_) return;
  if (auto s = apply_camera_profiles(cameras_, configs_, restore_); !s) {
    log::category("calib").error("putting the {} profile back: {}", to_string(restore_), s.error().message);
  }
}

Status ProfileLock::lock(CameraMode mode) {
  locked_ = true;  // a camera set before a failure is put back too
  return apply_camera_profiles(cameras_, configs_, mode);
}

Result<std::vector<CameraObservations>> capture_checkerboard(std::span<CameraSource* const> cameras,
                                                             CheckerboardJig& jig,
                                                             const JigCaptureOptions& options,
                                                             const ProgressFn& progress) {
  if (options.frames_per_view < 1 || options.settle_frames < 0) {
    return make_error("checkerboard capture: frames_per_view must be >= 1 and settle_frames >= 0");
  }
  std::vector<CameraObservations> out;
  for (auto* c : cameras) out.push_back({c->name(), c->size(), {}});
  const CheckerboardSpec spec = jig.spec();
  JigGuard guard{jig};
  ProfileLock profiles(cameras, options.profiles, CameraMode::sensing);
  if (auto s = profiles.lock(CameraMode::checkerboard); !s) return s.error();
  const int poses = jig.pose_count();
  for (int pose = 0; pose < poses; ++pose) {
    if (progress) progress({fmt::format("checkerboard pose {} of {}", pose + 1, poses), 100.0 * pose / poses});
    if (auto status = jig.present(pose); !status) return status.error();
    for (size_t c = 0; c < cameras.size(); ++c) {
      for (int k = 0; k < options.settle_frames; ++k) {
        if (auto f = cameras[c]->next_frame(); !f) return f.error();
      }
      cv::Mat sum;
      for (int k = 0; k < options.frames_per_view; ++k) {
        auto frame = cameras[c]->next_frame();
        if (!frame) return frame.error();
        if (sum.empty()) sum = cv::Mat::zeros(frame->image.size(), CV_32F);
        cv::accumulate(frame->image, sum);
      }
      cv::Mat average;
      sum.convertTo(average, CV_8U, 1.0 / options.frames_per_view);
      if (auto corners = detect_board(average, spec)) out[c].views.push_back({pose, std::move(corners->points), std::move(corners->ids)});
    }
  }
  if (progress) progress({"checkerboard capture done", 100});
  return out;
}

Result<std::vector<CameraObservations>> load_checkerboard_images(const std::filesystem::path& dir,
                                                                 const CheckerboardSpec& spec,
                                                                 const std::string& single_name,
                                                                 const ProgressFn& progress) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return make_error(fmt::format("{}: no such folder of checkerboard images", dir.string()));
  }
  std::vector<std::pair<std::string, std::vector<std::filesystem::path>>> cameras;
  std::vector<std::filesystem::path> subfolders;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.is_directory()) subfolders.push_back(e.path());
  }
  std::sort(subfolders.begin(), subfolders.end());
  for (const auto& sub : subfolders) {
    auto files = images_in(sub);
    if (!files.empty()) cameras.emplace_back(sub.filename().string(), std::move(files));
  }
  if (cameras.empty()) {
    auto files = images_in(dir);
    if (files.empty()) {
      return make_error(fmt::format("{}: no images (.png, .jpg, .bmp, .tif), and no camera folders holding them",
                                    dir.string()));
    }
    cameras.emplace_back(single_name, std::move(files));
  }
  // One view number per file name, shared by all cameras.
  std::map<std::string, int> view_of;
  for (const auto& [name, files] : cameras) {
    for (const auto& f : files) view_of.emplace(f.stem().string(), 0);
  }
  int next = 0;
  for (auto& [stem, view] : view_of) view = next++;

  std::vector<CameraObservations> out;
  size_t done = 0, total = 0;
  for (const auto& cam : cameras) total += cam.second.size();
  for (const auto& [name, files] : cameras) {
    CameraObservations obs{name, {}, {}};
    for (const auto& f : files) {
      if (progress) progress({fmt::format("finding the board in {}", f.filename().string()), 100.0 * done++ / total});
      const cv::Mat image = cv::imread(f.string(), cv::IMREAD_GRAYSCALE);
      if (image.empty()) return make_error(fmt::format("{}: cannot read the image", f.string()));
      const ImageSize size{image.cols, image.rows};
      if (obs.size.width == 0) obs.size = size;
      if (size != obs.size) {
        return make_error(fmt::format("{}: is {}x{}, but the other images of camera {} are {}x{}", f.string(),
                                      size.width, size.height, name, obs.size.width, obs.size.height));
      }
      if (auto corners = detect_board(image, spec)) {
        obs.views.push_back({view_of.at(f.stem().string()), std::move(corners->points), std::move(corners->ids)});
      }
    }
    out.push_back(std::move(obs));
  }
  return out;
}

}  // namespace touchshell::calib
