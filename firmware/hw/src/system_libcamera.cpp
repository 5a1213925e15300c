// The machine's libcamera behind LibcameraSystem and LibcameraSession (libcamera_camera.h).
// Only this file includes libcamera. What runs here without a camera: the camera manager's
// start and an empty camera list (touchshell cameras list); everything below acquire()
// needs a camera, so it has run on no hardware in this project yet (README's status table).

#include <fmt/format.h>
#include <sys/mman.h>

#include <libcamera/libcamera.h>
#include <libcamera/logging.h>

#include <cerrno>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>

#include "touchshell/core/log.h"
#include "touchshell/hw/libcamera_camera.h"

namespace touchshell::hw {
namespace {

namespace lc = libcamera;

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("libcamera");
  return l;
}

std::vector<LibcameraStreamOffer> offers_of(lc::Camera& camera, lc::StreamRole role) {
  std::vector<LibcameraStreamOffer> out;
  // A StreamRoles vector: later libcamera takes a Span of roles, which a vector converts to.
  const lc::StreamRoles roles{role};
  const std::unique_ptr<lc::CameraConfiguration> config = camera.generateConfiguration(roles);
  if (!config || config->size() == 0) return out;
  const lc::StreamFormats& formats = config->at(0).formats();
  for (const lc::PixelFormat& format : formats.pixelformats()) {
    LibcameraStreamOffer offer{format.toString(), {}};
    for (const lc::Size& size : formats.sizes(format)) {
      offer.sizes.push_back({static_cast<int>(size.width), static_cast<int>(size.height)});
    }
    out.push_back(std::move(offer));
  }
  return out;
}

std::string location_name(int32_t location) {
  switch (location) {
    case lc::properties::CameraLocationFront: return "front";
    case lc::properties::CameraLocationBack: return "back";
    case lc::properties::CameraLocationExternal: return "external";
    default: return "";
  }
}

void fill(lc::ControlList& list, const LibcameraControlValues& values) {
  if (values.ae_enable) list.set(lc::controls::AeEnable, *values.ae_enable);
  if (values.awb_enable) list.set(lc::controls::AwbEnable, *values.awb_enable);
  if (values.exposure_time_us) list.set(lc::controls::ExposureTime, *values.exposure_time_us);
  if (values.analogue_gain) list.set(lc::controls::AnalogueGain, *values.analogue_gain);
  if (values.frame_duration_limits_us) {
    const int64_t limits[2] = {values.frame_duration_limits_us->first, values.frame_duration_limits_us->second};
    list.set(lc::controls::FrameDurationLimits, lc::Span<const int64_t, 2>(limits));
  }
}

LibcameraMetadata metadata_of(const lc::ControlList& metadata) {
  LibcameraMetadata out;
  if (auto v = metadata.get(lc::controls::SensorTimestamp)) out.sensor_timestamp_ns = *v;
  if (auto v = metadata.get(lc::controls::ExposureTime)) out.exposure_time_us = *v;
  if (auto v = metadata.get(lc::controls::AnalogueGain)) out.analogue_gain = *v;
  if (auto v = metadata.get(lc::controls::FrameDuration)) out.frame_duration_us = *v;
  return out;
}

class SystemSession;

class SystemLibcamera final : public LibcameraSystem, public std::enable_shared_from_this<SystemLibcamera> {
 public:
  Status start() {
    // libcamera logs to stderr at its info level; ours says what matters. A person can still
    // ask for its own log with LIBCAMERA_LOG_LEVELS.
    setenv("LIBCAMERA_LOG_LEVELS", "*:ERROR", 0);
    manager_ = std::make_unique<lc::CameraManager>();
    if (const int r = manager_->start(); r != 0) {
      return make_error(fmt::format("libcamera: the camera manager does not start: {}", std::strerror(-r)));
    }
    return {};
  }
  ~SystemLibcamera() override {
    if (manager_) manager_->stop();
  }

  std::vector<LibcameraCameraInfo> cameras() override {
    std::vector<LibcameraCameraInfo> out;
    for (const std::shared_ptr<lc::Camera>& camera : manager_->cameras()) {
      LibcameraCameraInfo info;
      info.id = camera->id();
      const lc::ControlList& properties = camera->properties();
      info.model = properties.get(lc::properties::Model).value_or("");
      if (auto location = properties.get(lc::properties::Location)) info.location = location_name(*location);
      info.raw = offers_of(*camera, lc::StreamRole::Raw);
      info.processed = offers_of(*camera, lc::StreamRole::Viewfinder);
      for (const auto& [id, range] : camera->controls()) {
        info.controls.push_back({id->name(), range.min().toString(), range.max().toString()});
      }
      out.push_back(std::move(info));
    }
    return out;
  }

  Result<std::unique_ptr<LibcameraSession>> acquire(const std::string& id) override;

 private:
  std::unique_ptr<lc::CameraManager> manager_;
};

class SystemSession final : public LibcameraSession {
 public:
  SystemSession(std::shared_ptr<SystemLibcamera> system, std::shared_ptr<lc::Camera> camera)
      : system_(std::move(system)), camera_(std::move(camera)) {
    camera_->requestCompleted.connect(this, &SystemSession::on_completed);
    camera_->disconnected.connect(this, &SystemSession::on_disconnected);
  }

  ~SystemSession() override {
    if (started_) camera_->stop();  // completes every queued request as cancelled
    camera_->requestCompleted.disconnect(this);
    camera_->disconnected.disconnect(this);
    requests_.clear();
    for (const auto& m : maps_) munmap(m.address, m.length);
    if (allocator_ && stream_) allocator_->free(stream_);
    allocator_.reset();
    camera_->release();
  }

  Result<LibcameraStream> configure(const LibcameraStreamRequest& request) override {
    const lc::StreamRole role = request.role == LibcameraRole::raw ? lc::StreamRole::Raw : lc::StreamRole::Viewfinder;
    const lc::StreamRoles roles{role};
    config_ = camera_->generateConfiguration(roles);
    if (!config_ || config_->size() == 0) return make_error(fmt::format("it has no {} stream", to_string(request.role)));
    lc::StreamConfiguration& stream = config_->at(0);
    stream.pixelFormat = lc::PixelFormat::fromString(request.pixel_format);
    stream.size = lc::Size(static_cast<unsigned>(request.size.width), static_cast<unsigned>(request.size.height));
    stream.bufferCount = request.buffers;
    LibcameraStream granted;
    switch (config_->validate()) {
      case lc::CameraConfiguration::Valid: granted.validation = LibcameraValidation::valid; break;
      case lc::CameraConfiguration::Adjusted: granted.validation = LibcameraValidation::adjusted; break;
      case lc::CameraConfiguration::Invalid: granted.validation = LibcameraValidation::invalid; return granted;
    }
    granted.pixel_format = stream.pixelFormat.toString();
    granted.size = {static_cast<int>(stream.size.width), static_cast<int>(stream.size.height)};
    granted.stride = stream.stride;
    if (const int r = camera_->configure(config_.get()); r < 0) return make_error(fmt::format("configure: {}", std::strerror(-r)));
    stream_ = stream.stream();
    allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
    if (const int r = allocator_->allocate(stream_); r < 0) return make_error(fmt::format("allocating buffers: {}", std::strerror(-r)));
    const auto& buffers = allocator_->buffers(stream_);
    for (size_t i = 0; i < buffers.size(); ++i) {
      const lc::FrameBuffer::Plane& plane = buffers[i]->planes().front();
      // A plane may start inside its buffer (the planes of a YUV frame share one); map from
      // the start, which mmap needs aligned.
      const size_t length = static_cast<size_t>(plane.offset) + plane.length;
      void* address = mmap(nullptr, length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
      if (address == MAP_FAILED) return make_error(fmt::format("mapping buffer {}: {}", i, std::strerror(errno)));
      maps_.push_back({static_cast<uint8_t*>(address), length, plane.offset});
      std::unique_ptr<lc::Request> r = camera_->createRequest(i);
      if (!r) return make_error("it makes no request");
      if (const int e = r->addBuffer(stream_, buffers[i].get()); e < 0) return make_error(fmt::format("adding buffer {}: {}", i, std::strerror(-e)));
      requests_.push_back(std::move(r));
    }
    tags_.assign(requests_.size(), 0);
    granted.buffers = static_cast<unsigned>(requests_.size());
    return granted;
  }

  Status start(const LibcameraControlValues& controls) override {
    lc::ControlList list(camera_->controls());
    fill(list, controls);
    if (const int r = camera_->start(&list); r < 0) return make_error(fmt::format("start: {}", std::strerror(-r)));
    started_ = true;
    for (const auto& r : requests_) {
      if (const int e = camera_->queueRequest(r.get()); e < 0) return make_error(fmt::format("queueing a request: {}", std::strerror(-e)));
    }
    return {};
  }

  Status queue(unsigned request, const LibcameraControlValues* controls, uint64_t controls_tag) override {
    if (request >= requests_.size()) return make_error(fmt::format("no request {}", request));
    lc::Request* r = requests_[request].get();
    r->reuse(lc::Request::ReuseBuffers);
    if (controls) fill(r->controls(), *controls);
    tags_[request] = controls_tag;
    if (const int e = camera_->queueRequest(r); e < 0) return make_error(std::strerror(-e));
    return {};
  }

  Result<std::optional<LibcameraCompletion>> wait(Nanoseconds timeout) override {
    std::unique_lock lock(mutex_);
    ready_.wait_for(lock, std::chrono::nanoseconds(timeout), [&] { return !completed_.empty() || disconnected_; });
    if (completed_.empty()) {
      if (disconnected_) return make_error("libcamera reports the camera disconnected");
      return std::optional<LibcameraCompletion>{};
    }
    lc::Request* r = completed_.front();
    completed_.pop_front();
    lock.unlock();
    LibcameraCompletion c;
    c.request = static_cast<unsigned>(r->cookie());
    c.controls_tag = tags_[c.request];
    if (r->status() == lc::Request::RequestCancelled) {
      c.outcome = LibcameraCompletion::Outcome::cancelled;
      return std::optional<LibcameraCompletion>{c};
    }
    const lc::FrameBuffer* buffer = r->findBuffer(stream_);
    const lc::FrameMetadata& frame = buffer->metadata();
    c.outcome = frame.status == lc::FrameMetadata::FrameSuccess ? LibcameraCompletion::Outcome::frame : LibcameraCompletion::Outcome::failed;
    c.sequence = frame.sequence;
    c.buffer_timestamp_ns = frame.timestamp;
    c.metadata = metadata_of(r->metadata());
    const Mapped& m = maps_[c.request];
    const size_t used = frame.planes().empty() ? 0 : frame.planes()[0].bytesused;
    c.plane = {m.address + m.offset, std::min(used, m.length - m.offset)};
    return std::optional<LibcameraCompletion>{c};
  }

 private:
  // libcamera's thread: hand the request to the capture thread.
  void on_completed(lc::Request* request) {
    {
      std::lock_guard lock(mutex_);
      completed_.push_back(request);
    }
    ready_.notify_one();
  }
  void on_disconnected() {
    {
      std::lock_guard lock(mutex_);
      disconnected_ = true;
    }
    ready_.notify_one();
  }

  struct Mapped {
    uint8_t* address;
    size_t length;
    size_t offset;
  };
  std::shared_ptr<SystemLibcamera> system_;  // the camera manager outlives its cameras
  std::shared_ptr<lc::Camera> camera_;
  std::unique_ptr<lc::CameraConfiguration> config_;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  lc::Stream* stream_ = nullptr;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  std::vector<uint64_t> tags_;
  std::vector<Mapped> maps_;
  bool started_ = false;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<lc::Request*> completed_;
  bool disconnected_ = false;
};

Result<std::unique_ptr<LibcameraSession>> SystemLibcamera::acquire(const std::string& id) {
  std::shared_ptr<lc::Camera> camera = manager_->get(id);
  if (!camera) return make_error(fmt::format("libcamera has no camera '{}'", id));
  if (const int r = camera->acquire(); r < 0) {
    return make_error(r == -EBUSY ? std::string("another program has it (is a libcamera app or the desktop's camera service running?)")
                                  : std::string(std::strerror(-r)));
  }
  return std::unique_ptr<LibcameraSession>(std::make_unique<SystemSession>(shared_from_this(), std::move(camera)));
}

}  // namespace

Result<std::shared_ptr<LibcameraSystem>> system_libcamera() {
  // One camera manager per process (libcamera allows no more); it lives while a camera or a
  // caller holds it.
  static std::mutex mutex;
  static std::weak_ptr<SystemLibcamera> shared;
  std::lock_guard lock(mutex);
  if (auto system = shared.lock()) return std::shared_ptr<LibcameraSystem>(system);
  auto system = std::make_shared<SystemLibcamera>();
  if (auto s = system->start(); !s) return s.error();
  shared = system;
  logger().debug("libcamera {} started", lc::CameraManager::version());
  return std::shared_ptr<LibcameraSystem>(system);
}

}  // namespace touchshell::hw
