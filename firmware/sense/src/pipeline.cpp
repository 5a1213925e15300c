#include "touchshell/sense/pipeline.h"

#include <limits>

#include <fmt/format.h>

#include <algorithm>
#include <utility>

#include "touchshell/core/log.h"

namespace touchshell::sense {
namespace {

constexpr size_t kLatencyWindow = 2048;

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("sense");
  return l;
}

}  // namespace

Nanoseconds pairing_tolerance(const std::vector<double>& camera_fps) {
  if (camera_fps.empty()) return SensingPipeline::kDefaultPairingTolerance;
  const double slowest = *std::min_element(camera_fps.begin(), camera_fps.end());
  return static_cast<Nanoseconds>(1e9 / slowest / 2 + 0.5);
}

LatencyStats latency_stats(std::vector<double> latencies_ms) {
  LatencyStats s;
  s.samples = latencies_ms.size();
  if (latencies_ms.empty()) return s;
  auto at = [&](double q) {
    const size_t k = std::min(latencies_ms.size() - 1, static_cast<size_t>(q * static_cast<double>(latencies_ms.size() - 1) + 0.5));
    std::nth_element(latencies_ms.begin(), latencies_ms.begin() + static_cast<long>(k), latencies_ms.end());
    return latencies_ms[k];
  };
  s.p50_ms = at(0.50);
  s.p99_ms = at(0.99);
  s.max_ms = *std::max_element(latencies_ms.begin(), latencies_ms.end());
  return s;
}

SensingPipeline::SensingPipeline(SensingEngine engine, Now now, Nanoseconds pairing_tolerance)
    : engine_(std::move(engine)), now_(std::move(now)), queues_(static_cast<size_t>(engine_.camera_count()), pairing_tolerance),
      last_delivery_(queues_.cameras(), 0) {
  learning_frames_.resize(queues_.cameras());
  learning_ = !engine_.has_background();  // an engine given with a background senses at once
}

SensingPipeline::~SensingPipeline() { stop(); }

Status SensingPipeline::start(std::vector<Grabber> grabbers) {
  if (fusion_thread_.joinable()) return make_error("sensing: already started");
  if (!grabbers.empty() && grabbers.size() != queues_.cameras()) {
    return make_error(fmt::format("sensing: {} cameras for a lookup table of {}", grabbers.size(), queues_.cameras()));
  }
  {
    std::lock_guard lock(mutex_);
    stopping_ = false;
  }
  fusion_thread_ = std::thread([this] { fusion_loop(); });
  for (size_t c = 0; c < grabbers.size(); ++c) {
    capture_threads_.emplace_back([this, c, g = std::move(grabbers[c])]() mutable { capture_loop(static_cast<int>(c), std::move(g)); });
  }
  return {};
}

void SensingPipeline::stop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  for (std::thread& t : capture_threads_) {
    if (t.joinable()) t.join();
  }
  capture_threads_.clear();
  if (fusion_thread_.joinable()) fusion_thread_.join();
}

void SensingPipeline::push(int camera, TimedFrame frame) {
  if (camera < 0 || static_cast<size_t>(camera) >= queues_.cameras()) return;
  {
    std::lock_guard lock(mutex_);
    last_delivery_[static_cast<size_t>(camera)] = frame.timestamp;
    // A full queue: the fusion thread fell behind, or another camera did.
    counters_.frames_dropped += queues_.push(static_cast<size_t>(camera), std::move(frame));
  }
  ready_.notify_one();
}

void SensingPipeline::recapture_background() {
  std::lock_guard lock(mutex_);
  learning_ = true;
  ++learning_generation_;
  for (auto& f : learning_frames_) f.clear();
}

bool SensingPipeline::learning_background() const {
  std::lock_guard lock(mutex_);
  return learning_;
}

LatencyStats SensingPipeline::latency() const {
  std::lock_guard lock(mutex_);
  return latency_stats(latencies_ms_);
}

LatencyStats SensingPipeline::set_spread() const {
  std::lock_guard lock(mutex_);
  return latency_stats(spreads_ms_);
}

bool SensingPipeline::idle() const {
  std::lock_guard lock(mutex_);
  return !busy_ && queues_.empty();
}

PipelineCounters SensingPipeline::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

std::string SensingPipeline::last_error() const {
  std::lock_guard lock(mutex_);
  return last_error_;
}

void SensingPipeline::note_error(const std::string& message) {
  last_error_ = message;
  logger().warn("{}", message);
}

void SensingPipeline::capture_loop(int camera, Grabber grabber) {
  for (;;) {
    {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
    }
    auto frame = grabber();
    if (!frame) {
      std::lock_guard lock(mutex_);
      if (stopping_) return;
      ++counters_.capture_errors;
      note_error(fmt::format("camera {}: {}", camera, frame.error().message));
      continue;
    }
    push(camera, std::move(*frame));
  }
}

void SensingPipeline::fusion_loop() {
  std::vector<cv::Mat> images(queues_.cameras());
  for (;;) {
    Nanoseconds oldest = 0, spread = 0;
    bool learn = false;
    std::vector<std::vector<cv::Mat>> to_learn;  // taken out under the lock once there are enough
    uint64_t generation = 0;
    {
      std::unique_lock lock(mutex_);
      // A frame set needs a frame of every camera. A camera that has delivered nothing for
      // kMissingCameraAfter while another has (unplugged, or stalled) is left out, with an
      // empty image, so that sensing goes on with the rest; the background waits for every
      // camera.
      for (;;) {
        if (stopping_) return;
        counters_.frames_dropped += queues_.drop_late();
        if (queues_.all_have_frames()) break;
        // Every camera still missing has been silent that long (measured from its last
        // frame, not from the others', which a running camera keeps renewing).
        bool any = false, silent = true;
        const Nanoseconds now = now_();
        for (size_t c = 0; c < queues_.cameras(); ++c) {
          any = any || queues_.has_frame(c);
          if (!queues_.has_frame(c) && now - last_delivery_[c] < kMissingCameraAfter) silent = false;
        }
        if (!learning_ && any && silent) break;
        ready_.wait_for(lock, std::chrono::milliseconds(20));
      }
      auto set = queues_.take_set();
      counters_.frames_dropped += set.dropped;
      spread = set.spread;
      oldest = std::numeric_limits<Nanoseconds>::max();
      for (size_t c = 0; c < images.size(); ++c) {
        images[c] = set.frames[c] ? std::move(set.frames[c]->image) : cv::Mat();
        if (set.frames[c]) oldest = std::min(oldest, set.frames[c]->timestamp);
      }
      learn = learning_;
      if (learn) {
        // Each camera's frames count wherever it joins a set. Cameras that drop frames
        // unevenly (a busy capture thread, a recording of one) seldom give whole sets, and
        // learning from those alone took seconds, by when a finger could be in view.
        const auto wanted = static_cast<size_t>(engine_.options().background_frames);
        for (size_t c = 0; c < images.size(); ++c) {
          if (!images[c].empty() && learning_frames_[c].size() < wanted) learning_frames_[c].push_back(images[c]);
        }
        if (std::all_of(learning_frames_.begin(), learning_frames_.end(), [&](const auto& f) { return f.size() >= wanted; })) {
          to_learn = std::exchange(learning_frames_, std::vector<std::vector<cv::Mat>>(images.size()));
          generation = learning_generation_;
        }
      }
      busy_ = !learn || !to_learn.empty();
    }
    if (learn) {
      if (to_learn.empty()) continue;
      const Status learnt = engine_.learn_background(to_learn);
      std::lock_guard lock(mutex_);
      busy_ = false;
      if (!learnt) {
        ++counters_.processing_errors;
        note_error(learnt.error().message);
        continue;  // learns again from the next frames
      }
      // A re-capture asked for while learning starts over with the frames after it.
      if (generation == learning_generation_) learning_ = false;
      logger().info("background learnt from {} frame sets", engine_.options().background_frames);
      continue;
    }
    auto result = engine_.process(images, oldest);
    if (!result) {
      std::lock_guard lock(mutex_);
      busy_ = false;
      ++counters_.processing_errors;
      note_error(result.error().message);
      continue;
    }
    {
      std::lock_guard lock(mutex_);
      const double ms = static_cast<double>(now_() - oldest) * 1e-6;
      const double spread_ms = static_cast<double>(spread) * 1e-6;
      if (latencies_ms_.size() < kLatencyWindow) {
        latencies_ms_.push_back(ms);
        spreads_ms_.push_back(spread_ms);
      } else {
        latencies_ms_[latency_next_] = ms;
        spreads_ms_[latency_next_] = spread_ms;
      }
      latency_next_ = (latency_next_ + 1) % kLatencyWindow;
      ++counters_.frame_sets;
    }
    bus_.publish(*result);
    std::lock_guard lock(mutex_);
    busy_ = false;
  }
}

}  // namespace touchshell::sense
