#pragma once
// What the web server's threads hand the daemon's main loop, and the pictures they read from
// it. Private to the daemon (daemon.cpp).

#include <atomic>
#include <chrono>
#include <deque>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>

#include "touchshell/web/request.h"

namespace touchshell::app {

// Main-loop work the web server's threads ask for: each task runs on the main loop, which
// owns the devices, training and the store's calibrations; the asking thread waits. A task
// that has not started when its caller gives up is cancelled, never run later: the caller's
// 503 means that nothing changed, and the task's references to the caller's request stay
// valid for as long as it can run.
class MainLoopTasks {
 public:
  // Runs `f` on the main loop and returns its value, or rethrows what it threw. 503 when the
  // daemon is stopping or the loop has not started it within `timeout`.
  nlohmann::json run(std::function<nlohmann::json()> f, std::chrono::seconds timeout = std::chrono::seconds(5)) {
    auto task = std::make_shared<Task>(std::move(f));
    auto done = task->work.get_future();
    {
      std::lock_guard lock(mutex_);
      if (stopping_) throw web::ApiError{503, "the appliance is stopping"};
      tasks_.push_back(task);
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      if (!stopping_ && std::chrono::steady_clock::now() <= deadline) continue;
      int pending = kPending;
      if (task->state.compare_exchange_strong(pending, kCancelled)) throw web::ApiError{503, "the appliance is busy or stopping; nothing was changed; try again"};
      // It runs now: wait for its end.
    }
    return done.get();
  }
  // On the main loop.
  void drain() {
    std::deque<std::shared_ptr<Task>> tasks;
    {
      std::lock_guard lock(mutex_);
      tasks.swap(tasks_);
    }
    for (auto& t : tasks) {
      int pending = kPending;
      if (t->state.compare_exchange_strong(pending, kRunning)) t->work();
    }
  }
  void stop() {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    tasks_.clear();  // never run: their callers cancel them and answer 503
  }

 private:
  static constexpr int kPending = 0, kRunning = 1, kCancelled = 2;
  struct Task {
    explicit Task(std::function<nlohmann::json()> f) : work(std::move(f)) {}
    std::packaged_task<nlohmann::json()> work;
    std::atomic<int> state{kPending};
  };
  std::mutex mutex_;
  std::deque<std::shared_ptr<Task>> tasks_;
  std::atomic<bool> stopping_{false};
};

// A picture for the panel, encoded at most `fps` times a second.
class JpegCache {
 public:
  std::optional<std::string> get(double fps, int quality, const std::function<cv::Mat()>& source) {
    std::lock_guard lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (jpeg_.empty() || now - at_ >= std::chrono::duration<double>(1.0 / std::max(0.1, fps))) {
      cv::Mat picture = source();
      std::vector<uchar> bytes;
      if (picture.empty()) {
        jpeg_.clear();  // nothing to show now (training stopped): not the last picture forever
      } else if (cv::imencode(".jpg", picture, bytes, {cv::IMWRITE_JPEG_QUALITY, quality})) {
        jpeg_.assign(bytes.begin(), bytes.end());
        at_ = now;
      }
    }
    if (jpeg_.empty()) return std::nullopt;
    return jpeg_;
  }

 private:
  std::mutex mutex_;
  std::string jpeg_;
  std::chrono::steady_clock::time_point at_;
};

}  // namespace touchshell::app
