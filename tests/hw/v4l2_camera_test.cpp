// V4l2Camera against a constructed V4L2 device: it answers the ioctls as a UVC camera's
// driver does (enumeration, S_FMT, S_PARM, mmap buffers, DQBUF/QBUF), and can be told to be
// interrupted by signals, to be unplugged and to come back.
#include "touchshell/hw/v4l2_camera.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <cstring>
#include <deque>

namespace touchshell::hw {
namespace {

class FakeUvcCamera final : public V4l2Device {
 public:
  explicit FakeUvcCamera(SteppedClock& clock) : clock_(clock) {}

  // What it offers: MJPEG and YUYV at 640x480 (30 and 60 fps) and 1280x720 (30 fps).
  struct Mode {
    uint32_t fourcc;
    uint32_t width, height;
    std::vector<uint32_t> fps;
  };
  std::vector<Mode> modes{{V4L2_PIX_FMT_MJPEG, 640, 480, {30, 60}}, {V4L2_PIX_FMT_YUYV, 640, 480, {30, 60}},
                          {V4L2_PIX_FMT_YUYV, 1280, 720, {30}}};
  bool unplugged = false;
  int interrupt_every = 0;  // every n-th DQBUF is interrupted by a signal (EINTR) first
  std::vector<Nanoseconds> open_attempts;
  int streams = 0;
  uint32_t stride_padding = 16;

  int open(const std::string&) override {
    open_attempts.push_back(clock_.now());
    if (unplugged) {
      errno = ENOENT;  // the device node is gone
      return -1;
    }
    is_open_ = true;
    return 0;
  }
  void close() override {
    is_open_ = false;
    buffers_.clear();
    queued_.clear();
  }
  void* mmap(size_t length, int64_t offset) override {
    const size_t index = static_cast<size_t>(offset) / kPage;
    if (index >= buffers_.size() || length != buffers_[index].size()) {
      errno = EINVAL;
      return nullptr;
    }
    return buffers_[index].data();
  }
  void munmap(void*, size_t) override {}
  int wait_readable(int) override {
    if (unplugged) {
      errno = ENODEV;
      return -1;
    }
    clock_.advance(period());  // the next frame takes a frame period to arrive
    return queued_.empty() ? 0 : 1;
  }

  int ioctl(unsigned long request, void* argument) override {
    if (!is_open_) return fail(EBADF);
    switch (request) {
      case VIDIOC_QUERYCAP: {
        auto* cap = static_cast<v4l2_capability*>(argument);
        std::memset(cap, 0, sizeof(*cap));
        cap->capabilities = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS;
        cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
        return 0;
      }
      case VIDIOC_ENUM_FMT: {
        auto* desc = static_cast<v4l2_fmtdesc*>(argument);
        std::vector<uint32_t> formats;
        for (const auto& m : modes) {
          if (std::find(formats.begin(), formats.end(), m.fourcc) == formats.end()) formats.push_back(m.fourcc);
        }
        if (desc->index >= formats.size()) return fail(EINVAL);
        desc->pixelformat = formats[desc->index];
        return 0;
      }
      case VIDIOC_ENUM_FRAMESIZES: {
        auto* size = static_cast<v4l2_frmsizeenum*>(argument);
        std::vector<const Mode*> of;
        for (const auto& m : modes) if (m.fourcc == size->pixel_format) of.push_back(&m);
        if (size->index >= of.size()) return fail(EINVAL);
        size->type = V4L2_FRMSIZE_TYPE_DISCRETE;
        size->discrete.width = of[size->index]->width;
        size->discrete.height = of[size->index]->height;
        return 0;
      }
      case VIDIOC_ENUM_FRAMEINTERVALS: {
        auto* interval = static_cast<v4l2_frmivalenum*>(argument);
        for (const auto& m : modes) {
          if (m.fourcc == interval->pixel_format && m.width == interval->width && m.height == interval->height) {
            if (interval->index >= m.fps.size()) return fail(EINVAL);
            interval->type = V4L2_FRMIVAL_TYPE_DISCRETE;
            interval->discrete.numerator = 1;
            interval->discrete.denominator = m.fps[interval->index];
            return 0;
          }
        }
        return fail(EINVAL);
      }
      case VIDIOC_S_FMT: {
        auto* f = static_cast<v4l2_format*>(argument);
        format_ = f->fmt.pix;
        format_.bytesperline = format_.width * 2 + stride_padding;
        format_.sizeimage = format_.bytesperline * format_.height;
        f->fmt.pix = format_;
        return 0;
      }
      case VIDIOC_S_PARM: {
        auto* p = static_cast<v4l2_streamparm*>(argument);
        const double asked = static_cast<double>(p->parm.capture.timeperframe.denominator) / p->parm.capture.timeperframe.numerator;
        fps_ = asked >= 45 ? 60 : 30;  // the driver rounds to what it has
        p->parm.capture.timeperframe = {1, fps_};
        return 0;
      }
      case VIDIOC_REQBUFS: {
        auto* r = static_cast<v4l2_requestbuffers*>(argument);
        buffers_.assign(r->count, std::vector<uint8_t>(format_.sizeimage));
        return 0;
      }
      case VIDIOC_QUERYBUF: {
        auto* b = static_cast<v4l2_buffer*>(argument);
        if (b->index >= buffers_.size()) return fail(EINVAL);
        b->length = static_cast<uint32_t>(buffers_[b->index].size());
        b->m.offset = b->index * kPage;
        return 0;
      }
      case VIDIOC_QBUF: {
        if (unplugged) return fail(ENODEV);
        queued_.push_back(static_cast<v4l2_buffer*>(argument)->index);
        return 0;
      }
      case VIDIOC_STREAMON:
        ++streams;
        driver_sequence_ = 1000 * streams;  // each stream counts from its own start
        return 0;
      case VIDIOC_STREAMOFF:
        return unplugged ? fail(ENODEV) : 0;
      case VIDIOC_DQBUF: {
        if (unplugged) return fail(ENODEV);
        if (interrupt_every > 0 && ++dequeues_ % interrupt_every == 0 && !interrupted_) {
          interrupted_ = true;
          return fail(EINTR);
        }
        interrupted_ = false;
        if (queued_.empty()) return fail(EAGAIN);
        auto* b = static_cast<v4l2_buffer*>(argument);
        b->index = queued_.front();
        queued_.pop_front();
        // Every pixel's luma is the frame's number (mod 256); chroma 128.
        auto& bytes = buffers_[b->index];
        for (uint32_t y = 0; y < format_.height; ++y) {
          for (uint32_t x = 0; x < format_.width; ++x) {
            bytes[y * format_.bytesperline + 2 * x] = static_cast<uint8_t>(frames_made_);
            bytes[y * format_.bytesperline + 2 * x + 1] = 128;
          }
        }
        ++frames_made_;
        b->bytesused = format_.sizeimage;
        b->sequence = driver_sequence_++;
        b->flags = V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF;
        const Nanoseconds now = clock_.now();
        b->timestamp.tv_sec = now / kNanosecondsPerSecond;
        b->timestamp.tv_usec = (now % kNanosecondsPerSecond) / 1000;
        return 0;
      }
      default:
        return fail(ENOTTY);
    }
  }

  Nanoseconds period() const { return period_of(fps_); }
  uint8_t frames_made() const { return static_cast<uint8_t>(frames_made_); }

 private:
  static constexpr size_t kPage = 4096 * 1024;
  static int fail(int error) {
    errno = error;
    return -1;
  }
  SteppedClock& clock_;
  bool is_open_ = false, interrupted_ = false;
  v4l2_pix_format format_{};
  uint32_t fps_ = 30;
  std::vector<std::vector<uint8_t>> buffers_;
  std::deque<uint32_t> queued_;
  uint32_t driver_sequence_ = 0;
  uint64_t frames_made_ = 0;
  int dequeues_ = 0;
};

struct CameraUnderTest {
  SteppedClock clock{1'000'000'000};
  FakeUvcCamera* device = nullptr;
  std::unique_ptr<V4l2Camera> camera;
  explicit CameraUnderTest(ImageSize size = {640, 480}, double fps = 60) {
    auto owned = std::make_unique<FakeUvcCamera>(clock);
    device = owned.get();
    V4l2CameraOptions options;
    options.name = "cam1";
    options.device = "/dev/video2";
    options.size = size;
    options.fps = fps;
    camera = std::make_unique<V4l2Camera>(options, std::move(owned), clock);
  }
};

TEST(V4l2Camera, NegotiatesTheBoardsSizeAndRateInTheBestFormatAndDeliversItsLuma) {
  CameraUnderTest t;
  ASSERT_TRUE(t.camera->start());
  EXPECT_EQ(t.camera->format().fourcc, V4L2_PIX_FMT_YUYV) << "luma beats a JPEG decode";
  EXPECT_DOUBLE_EQ(t.camera->fps(), 60);
  Nanoseconds last = 0;
  for (uint64_t i = 0; i < 5; ++i) {
    auto frame = t.camera->next_frame();
    ASSERT_TRUE(frame) << frame.error().message;
    EXPECT_EQ(frame->sequence, i) << "sequences count from 0 at start, not from the driver's";
    EXPECT_EQ(frame->image.type(), CV_8UC1);
    EXPECT_EQ(frame->image.cols, 640);
    EXPECT_EQ(frame->image.at<uint8_t>(479, 639), i) << "the luma, past the driver's line padding";
    if (i > 0) {
      // Buffer timestamps are whole microseconds (a timeval).
      EXPECT_NEAR(static_cast<double>(frame->timestamp - last), static_cast<double>(period_of(60)), 1000);
    }
    last = frame->timestamp;
  }
  EXPECT_NEAR(static_cast<double>(last), static_cast<double>(t.clock.now() - period_of(60) / 2), 1000)
      << "an end-of-frame stamp moves back half a frame";
}

// A camera without an exposure control cannot have its exposure fixed: starting it with a
// profile is an error naming the camera, the control and how to list what it has.
TEST(V4l2Camera, AProfileOnACameraWithoutExposureControlIsAClearError) {
  CameraUnderTest t;
  auto pending = t.camera->set_controls({4000, std::nullopt});
  ASSERT_TRUE(pending) << "not open yet: kept for when it opens";
  const Status s = t.camera->start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("camera cam1 (/dev/video2): has no exposure control (V4L2_CID_EXPOSURE_ABSOLUTE)"), std::string::npos)
      << s.error().message;
  EXPECT_NE(s.error().message.find("--list-ctrls"), std::string::npos) << s.error().message;
}

TEST(V4l2Camera, RepeatsCallsThatASignalInterrupted) {
  CameraUnderTest t;
  t.device->interrupt_every = 2;
  ASSERT_TRUE(t.camera->start());
  for (uint64_t i = 0; i < 6; ++i) {
    auto frame = t.camera->next_frame();
    ASSERT_TRUE(frame) << frame.error().message;
    EXPECT_EQ(frame->sequence, i);
  }
}

TEST(V4l2Camera, ACameraWithoutTheBoardsSizeFailsToStartListingWhatItOffers) {
  CameraUnderTest t({800, 600});
  const Status s = t.camera->start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("cam1 (/dev/video2)"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("YUYV 1280x720 at 30 fps"), std::string::npos) << s.error().message;
}

TEST(V4l2Camera, AfterAnUnplugItReopensWithAGrowingPauseAndGoesOnWithTheSequenceGap) {
  CameraUnderTest t;
  ASSERT_TRUE(t.camera->start());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(t.camera->next_frame());
  t.device->unplugged = true;
  const Nanoseconds unplugged_at = t.clock.now();
  auto lost = t.camera->next_frame();
  ASSERT_FALSE(lost);
  EXPECT_NE(lost.error().message.find("cam1"), std::string::npos) << lost.error().message;
  // Unplugged for 2 s: every next_frame() returns (an error) within the wait slice, and the
  // reopen attempts come 0.2, 0.4, 0.8 ... s apart.
  int errors = 0;
  Nanoseconds before = t.clock.now();
  while (t.clock.now() < unplugged_at + 2'000'000'000) {
    ASSERT_FALSE(t.camera->next_frame());
    EXPECT_LE(t.clock.now() - before, 250'000'000 + 1) << "next_frame() blocks at most a wait slice";
    before = t.clock.now();
    ++errors;
  }
  const auto& attempts = t.device->open_attempts;
  ASSERT_GE(attempts.size(), 4u);  // the start, then the reopens
  EXPECT_EQ(attempts[1] - unplugged_at, 100'000'000 + 0) << "the first reopen a tenth of a second after the loss";
  EXPECT_EQ(attempts[2] - attempts[1], 200'000'000);
  EXPECT_EQ(attempts[3] - attempts[2], 400'000'000);
  EXPECT_GT(errors, 4);
  // Plugged back in: the next try opens it, and frames flow again with a gap in the sequence.
  t.device->unplugged = false;
  Result<Frame> back = make_error("not yet");
  for (int i = 0; i < 20 && !back; ++i) back = t.camera->next_frame();
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(t.camera->reconnects(), 1);
  EXPECT_EQ(t.device->streams, 2);
  EXPECT_GT(back->sequence, 3u) << "the frames missed while unplugged show as a gap";
  EXPECT_NEAR(static_cast<double>(back->sequence), 3 + static_cast<double>(t.clock.now() - unplugged_at) / period_of(60), 3);
  auto next = t.camera->next_frame();
  ASSERT_TRUE(next);
  EXPECT_EQ(next->sequence, back->sequence + 1);
  // A second loss starts from the short pause again.
  t.device->unplugged = true;
  const Nanoseconds again = t.clock.now();
  const size_t tries = attempts.size();
  ASSERT_FALSE(t.camera->next_frame());
  while (attempts.size() == tries) ASSERT_FALSE(t.camera->next_frame());
  EXPECT_EQ(attempts.back() - again, 100'000'000);
}

TEST(V4l2Camera, ACameraNotPluggedInAtStartStartsUnpluggedAndIsOpenedWhenItComes) {
  CameraUnderTest t;
  t.device->unplugged = true;
  ASSERT_TRUE(t.camera->start()) << "a missing camera is waited for, not an error";
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(t.camera->next_frame());
  t.device->unplugged = false;
  Result<Frame> frame = make_error("not yet");
  for (int i = 0; i < 20 && !frame; ++i) frame = t.camera->next_frame();
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_EQ(t.camera->format().fourcc, V4L2_PIX_FMT_YUYV);
}

TEST(V4l2Camera, StopReleasesTheDeviceAndStartOpensItAgain) {
  CameraUnderTest t;
  ASSERT_TRUE(t.camera->start());
  ASSERT_TRUE(t.camera->next_frame());
  t.camera->stop();
  EXPECT_FALSE(t.camera->next_frame());
  ASSERT_TRUE(t.camera->start());
  auto f = t.camera->next_frame();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->sequence, 0u);
}

}  // namespace
}  // namespace touchshell::hw
