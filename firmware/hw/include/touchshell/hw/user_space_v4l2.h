#pragma once
// A V4L2 capture device in user space whose frames come from a CameraSource: the driver's
// side of every ioctl V4l2Camera makes (capabilities, one GREY format at the source's size
// and rate, S_FMT with a padded stride, S_PARM, mmap buffers, QBUF/DQBUF with the driver's
// sequence and an end-of-frame monotonic timestamp, STREAMON/OFF), and the controls a
// sensor driver has: V4L2_CID_EXPOSURE_AUTO, V4L2_CID_EXPOSURE_ABSOLUTE (100 us units),
// V4L2_CID_AUTOGAIN and V4L2_CID_ANALOGUE_GAIN (the source's gain multiplier in hundredths:
// 100 is x1), set on the source through its set_controls(). With a sim rig's camera
// behind it the real V4L2 backend runs whole where there is no camera: a board whose sim
// section says `"cameras_through_v4l2": true` (board/sim-v4l2) calibrates and trains through
// V4l2Camera's negotiation, buffers and timestamps.
//
// Threads: as V4l2Camera's, the camera's capture thread only.

#include <linux/videodev2.h>

#include <deque>
#include <vector>

#include "touchshell/devices/camera_source.h"
#include "touchshell/hw/v4l2_camera.h"

namespace touchshell::hw {

class UserSpaceV4l2Device final : public V4l2Device {
 public:
  // `source` must outlive this device; it is started on STREAMON and stopped on STREAMOFF.
  explicit UserSpaceV4l2Device(CameraSource& source) : source_(source) {}

  int open(const std::string& path) override;
  void close() override;
  int ioctl(unsigned long request, void* argument) override;
  void* mmap(size_t length, int64_t offset) override;
  void munmap(void*, size_t) override {}
  // A queued buffer is always ready: DQBUF waits for the source's next frame, as a driver's
  // DQBUF would after the poll.
  int wait_readable(int timeout_ms) override;

  // Bytes of padding at the end of each row, as drivers align rows.
  static constexpr uint32_t kRowPadding = 32;

 private:
  int dequeue(void* argument);
  int query_control(void* argument) const;
  int controls(unsigned long request, void* argument);
  CameraSource& source_;
  // The controls' current values, as a driver keeps them across open and close.
  int32_t exposure_auto_ = V4L2_EXPOSURE_APERTURE_PRIORITY, autogain_ = 1;
  int32_t exposure_100us_ = 80, gain_hundredths_ = 100;
  bool open_ = false, streaming_ = false;
  uint32_t bytes_per_line_ = 0;
  std::vector<std::vector<uint8_t>> buffers_;
  std::deque<uint32_t> queued_;
  uint32_t sequence_ = 0;
  uint64_t source_sequence_ = 0;  // the next sequence the source should deliver (gaps: drops)
};

}  // namespace touchshell::hw
