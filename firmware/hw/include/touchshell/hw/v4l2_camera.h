#pragma once
// A V4L2 camera (a USB UVC camera, a CSI sensor behind a V4L2 driver): negotiates the board's
// resolution and rate (v4l2_format.h), streams into mmap'ed buffers, stamps frames with the
// buffers' monotonic timestamps, repeats ioctls the kernel interrupts (retry.h), and when the
// camera goes away (ENODEV: unplugged) closes it and reopens it with a growing pause
// (backoff.h) until it is back. The device calls go through V4l2Device, so that all of this
// runs in the tests against a constructed device; the real one is libv4l2's.
//
// Threads: start(), next_frame() and stop() from the camera's capture thread.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "touchshell/devices/camera_source.h"
#include "touchshell/devices/clock.h"
#include "touchshell/hw/backoff.h"
#include "touchshell/hw/retry.h"
#include "touchshell/hw/v4l2_format.h"

namespace touchshell::hw {

// The calls a V4L2 camera needs, with the kernel's conventions: -1 and errno on failure.
class V4l2Device {
 public:
  virtual ~V4l2Device() = default;
  virtual int open(const std::string& path) = 0;  // 0 or -1 (errno)
  virtual void close() = 0;
  virtual int ioctl(unsigned long request, void* argument) = 0;
  virtual void* mmap(size_t length, int64_t offset) = 0;  // nullptr and errno on failure
  virtual void munmap(void* address, size_t length) = 0;
  // Waits until a buffer can be dequeued: 1, 0 on timeout, -1 (errno).
  virtual int wait_readable(int timeout_ms) = 0;
};

// The system's device, through libv4l2 (which also converts the odd formats some cameras
// have). Null when this build has no V4L2 backend.
std::unique_ptr<V4l2Device> make_system_v4l2_device();

struct V4l2CameraOptions {
  std::string name;    // the board's camera name, in every message
  std::string device;  // /dev/videoN or a /dev/v4l/by-path link
  ImageSize size;
  double fps = 60;
  int buffers = 4;                       // few: an old frame waiting in a queue is latency
  Nanoseconds frame_timeout = 1'000'000'000;  // no frame for this long: an error (the camera stays open)
  Nanoseconds reconnect_wait_slice = 250'000'000;  // next_frame() returns at least this often while unplugged
  BackoffOptions backoff;
  RetryOptions retry;
};

class V4l2Camera final : public CameraSource {
 public:
  V4l2Camera(V4l2CameraOptions options, std::unique_ptr<V4l2Device> device, Clock& clock);
  ~V4l2Camera() override;

  const std::string& name() const override { return options_.name; }
  ImageSize size() const override { return options_.size; }
  double fps() const override { return fps_; }
  // Opens and negotiates; the error says what the camera offers when it lacks the format. A
  // camera that is not plugged in (its node cannot be opened) is no error: it starts
  // unplugged and next_frame() opens it once it is there.
  Status start() override;
  void stop() override;
  // The next frame; while the camera is unplugged, an error at least every
  // reconnect_wait_slice, and a frame again once it is back (the sequence then jumps by the
  // frames missed).
  Result<Frame> next_frame() override;
  // Auto exposure, auto gain and auto white balance off where the driver has them, then
  // V4L2_CID_EXPOSURE_ABSOLUTE (100 us units) and, when asked, V4L2_CID_ANALOGUE_GAIN (else
  // V4L2_CID_GAIN) in the driver's units, in one VIDIOC_S_EXT_CTRLS; read back with
  // G_EXT_CTRLS and logged. Applied now when the camera is open (the read-back is
  // returned), else when it opens (the values asked are returned); and after every reopen.
  Result<CameraControls> set_controls(const CameraControls& controls) override;

  const FormatChoice& format() const { return format_; }
  int reconnects() const { return reconnects_; }

 private:
  Status open_device();  // fails when the node cannot be opened: not plugged in
  Status stream();       // on an open device: negotiate, map the buffers, stream on
  Status open_and_stream();
  Result<CameraControls> apply_controls();  // on an open device
  void close_device();
  Result<std::vector<OfferedFormat>> enumerate();
  int call(unsigned long request, void* argument);
  Error lost(const std::string& what, int error);

  struct Buffer {
    void* address = nullptr;
    size_t length = 0;
  };
  V4l2CameraOptions options_;
  std::unique_ptr<V4l2Device> device_;
  Clock& clock_;
  ReconnectBackoff backoff_;
  FormatChoice format_;
  double fps_;
  uint32_t bytes_per_line_ = 0;
  std::vector<Buffer> buffers_;
  bool open_ = false, streaming_ = false, started_ = false;
  Nanoseconds next_attempt_ = 0;
  // Sequence numbers: ours count from 0 at start(), across reconnects.
  uint64_t next_sequence_ = 0;
  bool first_of_stream_ = true;
  uint32_t stream_first_sequence_ = 0;
  uint64_t stream_sequence_base_ = 0;
  Nanoseconds last_timestamp_ = 0;
  int reconnects_ = 0;
  std::optional<CameraControls> controls_;  // what set_controls() asked, kept for every open
};

}  // namespace touchshell::hw
