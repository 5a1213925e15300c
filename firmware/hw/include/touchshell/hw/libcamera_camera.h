#pragma once
// A libcamera camera (a CSI sensor behind an ISP: a Raspberry Pi's, a Compute Module's), the
// way V4l2Camera is a V4L2 one: it finds the board's camera among libcamera's, asks for the
// board's size in the best grey (libcamera_stream.h), logs what validation adjusted, sends
// the board's control profile with the requests and reads back what the pipeline applied
// from each request's metadata, recycles its requests, stamps frames with the sensor's
// timestamp, counts sequence gaps as drops, and when the camera goes away waits for it and
// reopens it with a growing pause (backoff.h).
//
// libcamera itself sits behind LibcameraSystem and LibcameraSession, which speak in the plain
// values of libcamera_stream.h, so that all of the above runs in the tests against a
// constructed camera. What runs only where libcamera has a camera: the system's session
// (system_libcamera.cpp: CameraManager, the configuration, FrameBufferAllocator, mapping
// the buffers, the request and disconnect signals).
//
// Threads: start(), next_frame(), set_controls() and stop() from the camera's capture thread.

#include <deque>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/clock.h"
#include "touchshell/hw/backoff.h"
#include "touchshell/hw/libcamera_stream.h"

namespace touchshell::hw {

// One completed request.
struct LibcameraCompletion {
  enum class Outcome { frame, failed, cancelled };
  Outcome outcome = Outcome::frame;
  unsigned request = 0;     // which of the session's requests, to queue it again
  uint64_t controls_tag = 0;  // the tag the controls that rode on it were queued with (0: none)
  uint32_t sequence = 0;    // FrameMetadata::sequence: the sensor's frame count
  uint64_t buffer_timestamp_ns = 0;  // FrameMetadata::timestamp
  LibcameraMetadata metadata;
  std::span<const uint8_t> plane;  // the first plane's bytes, valid until the request is queued again
};

// An acquired camera. Its requests are numbered 0 .. buffers-1.
class LibcameraSession {
 public:
  virtual ~LibcameraSession() = default;  // stops, frees the buffers and releases the camera
  // Generates a configuration for the role, asks for the format, size and buffer count,
  // validates it and configures the camera with what validation left; allocates and maps the
  // buffers and makes one request per buffer. Returns what was granted.
  virtual Result<LibcameraStream> configure(const LibcameraStreamRequest& request) = 0;
  // Starts the camera with `controls` and queues every request.
  virtual Status start(const LibcameraControlValues& controls) = 0;
  // Queues request `request` again (its buffer reused), with `controls` on it when given.
  virtual Status queue(unsigned request, const LibcameraControlValues* controls, uint64_t controls_tag) = 0;
  // The next completed request; nullopt when none completes within `timeout`; an error when
  // the camera was disconnected.
  virtual Result<std::optional<LibcameraCompletion>> wait(Nanoseconds timeout) = 0;
};

// The machine's libcamera: one camera manager for every camera of a process.
class LibcameraSystem {
 public:
  virtual ~LibcameraSystem() = default;
  virtual std::vector<LibcameraCameraInfo> cameras() = 0;  // those attached now
  virtual Result<std::unique_ptr<LibcameraSession>> acquire(const std::string& id) = 0;
};

// The process's libcamera (started on the first call, shared by every camera); an error when
// this build has no libcamera or its camera manager does not start.
Result<std::shared_ptr<LibcameraSystem>> system_libcamera();

struct LibcameraCameraOptions {
  std::string name;    // the board's camera name, in every message
  std::string device;  // the camera id, a model, or model#N (find_libcamera_camera)
  ImageSize size;
  double fps = 60;
  unsigned buffers = 4;                       // few: an old frame waiting in a queue is latency
  Nanoseconds frame_timeout = 1'000'000'000;  // no frame for this long: an error (the camera stays open)
  Nanoseconds reconnect_wait_slice = 250'000'000;  // next_frame() returns at least this often while it is away
  int settle_frames = 10;  // set_controls() while streaming reads back at most this many frames
  BackoffOptions backoff;
};

class LibcameraCamera final : public CameraSource {
 public:
  LibcameraCamera(LibcameraCameraOptions options, std::shared_ptr<LibcameraSystem> system, Clock& clock);
  ~LibcameraCamera() override;

  const std::string& name() const override { return options_.name; }
  ImageSize size() const override { return options_.size; }
  double fps() const override { return options_.fps; }
  // Finds, configures and starts the camera. A camera libcamera does not have (yet) is no
  // error: it starts away and next_frame() opens it once it is there. A camera that is there
  // but cannot give the board's stream is.
  Status start() override;
  void stop() override;
  // The next frame; while the camera is away, an error at least every reconnect_wait_slice,
  // and frames again once it is back (the sequence then jumps by the frames missed).
  Result<Frame> next_frame() override;
  // Auto exposure (and auto white balance) off, ExposureTime and AnalogueGain, with the frame
  // duration held at the board's rate. While streaming they ride on the next request, and
  // the frames after it are read until their metadata shows them applied (at most
  // settle_frames; the frames are kept for next_frame()); what the metadata shows is
  // returned. Else they are sent with the start, and returned as asked.
  Result<CameraControls> set_controls(const CameraControls& controls) override;

  const std::optional<LibcameraStream>& stream_granted() const { return granted_; }
  // What the latest frame's metadata says the pipeline applied.
  const std::optional<CameraControls>& controls_applied() const { return applied_; }
  uint64_t frames_dropped() const { return dropped_; }  // sequence gaps within a stream
  int reconnects() const { return reconnects_; }

 private:
  enum class Opened { streaming, absent };
  Result<Opened> open_and_stream();
  void close_session();
  Error lost(const std::string& what);
  // The next completed request, its request queued again (with the controls waiting to be
  // sent). An error: the camera is lost or sent nothing in time.
  struct Taken {
    std::optional<Frame> frame;  // none: a cancelled request, or a frame that failed (problem)
    std::string problem;
    LibcameraMetadata metadata;
    uint64_t controls_tag = 0;  // the controls that rode on its request
  };
  Result<Taken> take_completion();
  Frame to_frame(const LibcameraCompletion& completion, const cv::Mat& image);
  std::string where() const;

  LibcameraCameraOptions options_;
  std::shared_ptr<LibcameraSystem> system_;
  Clock& clock_;
  ReconnectBackoff backoff_;
  std::unique_ptr<LibcameraSession> session_;
  std::optional<LibcameraCameraInfo> camera_;
  std::optional<LibcameraStream> granted_;
  uint32_t grey_fourcc_ = 0;
  bool started_ = false;
  Nanoseconds next_attempt_ = 0;
  std::optional<CameraControls> controls_;      // what set_controls() asked, kept for every open
  std::optional<LibcameraControlValues> queued_controls_;  // to ride on the next request queued
  uint64_t controls_tag_ = 0;                   // counts the control sets sent
  std::optional<CameraControls> applied_;
  bool logged_applied_ = false;
  int frames_unsettled_ = 0;
  std::deque<Frame> pending_;  // frames read while settling controls
  // Sequence numbers: ours count from 0 at start(), across reconnects.
  uint64_t next_sequence_ = 0;
  bool first_of_stream_ = true;
  uint32_t last_sensor_sequence_ = 0;
  Nanoseconds last_timestamp_ = 0;
  uint64_t dropped_ = 0;
  int reconnects_ = 0;
};

}  // namespace touchshell::hw
