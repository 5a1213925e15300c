#include "touchshell/calib/scan_capture.h"

#include <fmt/format.h>

#include <opencv2/imgproc.hpp>

#include "touchshell/core/log.h"
#include "touchshell/devices/ir_mode.h"

namespace touchshell::calib {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("calib");
  return l;
}

// Puts every GPIO line back to the state it had, when the capture ends.
class GpioRestore {
 public:
  explicit GpioRestore(std::span<GpioLine* const> lines) {
    for (GpioLine* line : lines) {
      auto state = line->is_active();
      if (state) saved_.emplace_back(line, *state);
    }
  }
  ~GpioRestore() {
    for (auto& [line, state] : saved_) {
      if (auto s = line->set_active(state); !s) logger().error("restoring gpio {}: {}", line->role(), s.error().message);
    }
  }
  GpioRestore(const GpioRestore&) = delete;
  GpioRestore& operator=(const GpioRestore&) = delete;

 private:
  std::vector<std::pair<GpioLine*, bool>> saved_;
};

Result<cv::Mat> grab(CameraSource& camera) {
  auto frame = camera.next_frame();
  if (!frame) return frame.error();
  return frame->image;
}

}  // namespace

Status ScanCaptureOptions::check() const {
  if (frames_per_pattern < 1) return make_error("scan capture: frames_per_pattern must be >= 1");
  if (max_latency_frames < 1) return make_error("scan capture: max_latency_frames must be >= 1");
  if (!(change_dn > 0)) return make_error("scan capture: change_dn must be > 0");
  return {};
}

Result<ScanCapture> capture_patterns(std::span<CameraSource* const> cameras, ProjectorOutput& projector,
                                     std::span<GpioLine* const> lines, const std::vector<Pattern>& patterns,
                                     const ScanCaptureOptions& options, const ProgressFn& progress) {
  if (auto s = options.check(); !s) return s.error();
  if (cameras.empty()) return make_error("scan capture: no cameras");
  GpioRestore restore(lines);
  if (auto s = set_ir_mode(lines, false); !s) return s.error();
  ProfileLock profiles(cameras, options.profiles, CameraMode::sensing);
  if (auto s = profiles.lock(CameraMode::scan); !s) return s.error();

  const ImageSize size = projector.size();
  const cv::Mat black(size.height, size.width, CV_8UC1, cv::Scalar(0));
  const cv::Mat white(size.height, size.width, CV_8UC1, cv::Scalar(255));
  ScanCapture out;
  out.frames_per_pattern = options.frames_per_pattern;

  // Measure the display latency once: black until the picture is still, then white, and
  // count camera 0's frames until it brightens.
  if (progress) progress({"measuring the display latency", 0});
  if (auto s = projector.show(black); !s) return s.error();
  cv::Scalar reference;
  for (int k = 0; k <= options.max_latency_frames; ++k) {
    auto image = grab(*cameras[0]);
    if (!image) return image.error();
    reference = cv::mean(*image);
  }
  if (auto s = projector.show(white); !s) return s.error();
  out.latency_frames = -1;
  for (int k = 1; k <= options.max_latency_frames; ++k) {
    auto image = grab(*cameras[0]);
    if (!image) return image.error();
    if (cv::mean(*image)[0] > reference[0] + options.change_dn) {
      out.latency_frames = k;
      break;
    }
  }
  if (out.latency_frames < 0) {
    return make_error(fmt::format("scan capture: camera {} saw no change within {} frames of the projector "
                                  "turning white; is the projector on and the IR-pass filter out?",
                                  cameras[0]->name(), options.max_latency_frames));
  }
  logger().info("display latency: {} frame(s)", out.latency_frames);

  for (size_t p = 0; p < patterns.size(); ++p) {
    if (progress) {
      progress({fmt::format("pattern {} of {}: {}", p + 1, patterns.size(), patterns[p].name),
                100.0 * static_cast<double>(p) / static_cast<double>(patterns.size())});
    }
    if (auto s = projector.show(patterns[p].image); !s) return s.error();
    std::vector<cv::Mat> images;
    std::vector<Nanoseconds> stamps;
    for (size_t c = 0; c < cameras.size(); ++c) {
      // Frames until the change, counted from camera 0's clock; other cameras skip as many.
      for (int k = 0; k < out.latency_frames; ++k) {
        if (auto image = grab(*cameras[c]); !image) return image.error();
      }
      cv::Mat sum = cv::Mat::zeros(cameras[c]->size().height, cameras[c]->size().width, CV_32F);
      for (int k = 0; k < options.frames_per_pattern; ++k) {
        auto frame = cameras[c]->next_frame();
        if (!frame) return frame.error();
        if (k == 0) stamps.push_back(frame->timestamp);
        cv::accumulate(frame->image, sum);
      }
      cv::Mat average;
      sum.convertTo(average, CV_8U, 1.0 / options.frames_per_pattern);
      images.push_back(average);
    }
    out.images[patterns[p].name] = std::move(images);
    out.timestamps[patterns[p].name] = std::move(stamps);
  }
  if (auto s = projector.show(black); !s) return s.error();
  if (progress) progress({"patterns captured", 100});
  return out;
}

}  // namespace touchshell::calib
