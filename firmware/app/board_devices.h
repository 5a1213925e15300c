#pragma once
// The daemon's hold on the board's devices while it does not train: opened through
// board_device_set.h (the one place a board's devices are made), one capture thread per
// camera counting frames for the health report, and the projector's picture kept for the
// panel. Private to the daemon (daemon.cpp).

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <thread>
#include <vector>

#include "touchshell/app/board_device_set.h"
#include "touchshell/app/kms_projector.h"
#include "touchshell/app/training.h"
#include "touchshell/core/log.h"
#include "touchshell/devices/ir_mode.h"
#include "touchshell/sim/rig.h"

namespace touchshell::app {

// Frames per camera since the last report. Written by the capture threads, read by the main
// loop.
struct CaptureCounters {
  std::vector<std::atomic<uint64_t>> frames;
  std::vector<std::atomic<uint64_t>> dropped;
  std::vector<std::atomic<uint64_t>> frames_total;
  std::vector<uint64_t> frames_reported;  // the main loop's
  explicit CaptureCounters(size_t n) : frames(n), dropped(n), frames_total(n), frames_reported(n, 0) {}
};

// The board's devices, open: the simulated rig on a sim board, the real backends
// (firmware/hw) otherwise. Without training the cameras run anyway, one capture thread per
// camera (the threads DESIGN.md §5 asks for), so that the status shows each camera's health.
class BoardDevices {
 public:
  static Result<std::unique_ptr<BoardDevices>> open(const Board& board) {
    auto devices = std::unique_ptr<BoardDevices>(new BoardDevices());
    auto opened = open_board_devices(board, devices->clock_, open_kms_projector);
    if (!opened) return opened.error();
    devices->rig_ = opened->rig;
    devices->devices_ = std::move(opened->devices);
    devices->cameras_ = devices->devices_->camera_sources();
    return devices;
  }

  DeviceSet& devices() { return *devices_; }
  // The simulated rig, or null on real devices.
  sim::Rig* rig() { return rig_; }
  Clock& clock() { return devices_->clock(); }
  // The last picture show() put on the projector.
  cv::Mat picture() const {
    std::lock_guard lock(picture_mutex_);
    return picture_;
  }

  // Without training: the cameras run at their rate anyway, counted (the health report).
  void start() {
    set_ir(true);
    counters_ = std::make_unique<CaptureCounters>(cameras_.size());
    window_start_ = std::chrono::steady_clock::now();
    health_start_ = window_start_;
    for (size_t i = 0; i < cameras_.size(); ++i) {
      threads_.emplace_back([this, i] { capture(i); });
    }
  }

  // Frames a second per camera since the last call (the status), while the cameras run
  // without training.
  std::vector<CameraHealth> health() {
    std::vector<CameraHealth> out;
    if (!counters_) return out;
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::max(1e-3, std::chrono::duration<double>(now - health_start_).count());
    health_start_ = now;
    for (size_t i = 0; i < cameras_.size(); ++i) {
      const uint64_t total = counters_->frames_total[i].load();
      out.push_back({cameras_[i]->name(), static_cast<double>(total - counters_->frames_reported[i]) / seconds, total});
      counters_->frames_reported[i] = total;
    }
    return out;
  }
  bool running() const { return counters_ != nullptr; }

  // Called from the main loop every few seconds.
  // The frame rates since the cameras started or the last report.
  void report() {
    if (!counters_) return;
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - window_start_).count();
    window_start_ = now;
    for (size_t i = 0; i < cameras_.size(); ++i) {
      const uint64_t frames = counters_->frames[i].exchange(0);
      const uint64_t dropped = counters_->dropped[i].exchange(0);
      log::category("daemon").info("camera {}: {:.1f} fps, {} dropped in {:.1f} s", cameras_[i]->name(), frames / seconds, dropped, seconds);
    }
  }

  ~BoardDevices() { stop_cameras(); }
  // Stops the capture threads (training or a calibration takes the cameras).
  void stop_cameras() {
    stop_ = true;
    for (auto& t : threads_) t.join();
    threads_.clear();
    counters_.reset();
    stop_ = false;
    if (devices_) set_ir(false);  // safe levels: light off, filters out (none if they never opened)
  }
  // The projector's picture (the calibration-needed screen).
  void show(const cv::Mat& bgr) {
    {
      std::lock_guard lock(picture_mutex_);
      picture_ = bgr.clone();
    }
    if (auto shown = devices_->projector().show(bgr); !shown) log::category("daemon").error("{}", shown.error().message);
  }

 private:
  BoardDevices() = default;

  void set_ir(bool on) {
    if (auto status = set_ir_mode(devices_->gpio_lines(), on); !status) log::category("daemon").error("{}", status.error().message);
  }

  // The capture thread of camera i. A real camera's error (unplugged, a frame that timed
  // out) does not end it: the camera reopens itself, and its health shows the gap.
  void capture(size_t i) {
    CameraSource& camera = *cameras_[i];
    if (auto status = camera.start(); !status) {
      log::category("daemon").error("{}", status.error().message);
      return;
    }
    uint64_t expected = 0;
    auto logged = std::chrono::steady_clock::now() - std::chrono::hours(1);
    while (!stop_) {
      auto frame = camera.next_frame();
      if (!frame) {
        if (rig_) {
          log::category("daemon").error("{}", frame.error().message);
          return;
        }
        if (std::chrono::steady_clock::now() - logged > std::chrono::seconds(5)) {
          log::category("daemon").warn("{}", frame.error().message);
          logged = std::chrono::steady_clock::now();
        }
        continue;
      }
      counters_->frames[i]++;
      counters_->frames_total[i]++;
      if (frame->sequence > expected) counters_->dropped[i] += frame->sequence - expected;
      expected = frame->sequence + 1;
    }
    camera.stop();
  }

  SteadyClock clock_;
  std::unique_ptr<DeviceSet> devices_;
  sim::Rig* rig_ = nullptr;
  std::vector<CameraSource*> cameras_;
  std::unique_ptr<CaptureCounters> counters_;
  std::chrono::steady_clock::time_point window_start_, health_start_;
  std::vector<std::thread> threads_;
  std::atomic<bool> stop_{false};
  mutable std::mutex picture_mutex_;
  cv::Mat picture_;
};

}  // namespace touchshell::app
