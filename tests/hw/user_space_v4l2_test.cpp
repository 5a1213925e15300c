// V4l2Camera over a UserSpaceV4l2Device: the real V4L2 backend reading a CameraSource through
// the ioctls a driver answers. Frames arrive whole past the padded stride, with the source's
// times (to the microsecond of a timeval) and its dropped frames as sequence gaps.
#include "touchshell/hw/user_space_v4l2.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <cerrno>
#include <set>

#include "touchshell/hw/v4l2_camera.h"

namespace touchshell::hw {
namespace {

// Frames whose every pixel holds (sequence * 7 + x + y) mod 256, at 60 fps; `skip` drops
// frames at those sequences.
class PatternSource final : public CameraSource {
 public:
  explicit PatternSource(SteppedClock& clock) : clock_(clock) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return {64, 48}; }
  double fps() const override { return 60; }
  Status start() override {
    ++starts;
    return {};
  }
  void stop() override { ++stops; }
  Result<CameraControls> set_controls(const CameraControls& c) override {
    controls.push_back(c);
    return c;
  }
  std::vector<CameraControls> controls;
  Result<Frame> next_frame() override {
    while (skip.count(next_)) ++next_;
    clock_.advance(period_of(60));
    Frame f;
    f.sequence = next_++;
    f.timestamp = clock_.now() - period_of(60) / 2 + 123;  // not on a microsecond: the timeval rounds it
    f.image = cv::Mat(48, 64, CV_8UC1);
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 64; ++x) f.image.at<uint8_t>(y, x) = static_cast<uint8_t>(f.sequence * 7 + x + y);
    }
    last_timestamp = f.timestamp;
    return f;
  }
  std::set<uint64_t> skip;
  int starts = 0, stops = 0;
  Nanoseconds last_timestamp = 0;

 private:
  SteppedClock& clock_;
  std::string name_ = "pattern";
  uint64_t next_ = 0;
};

// V4l2Camera for the 64 x 48 pattern at 60 fps, over a user-space device reading `source`.
V4l2Camera camera_over(PatternSource& source, Clock& clock) {
  V4l2CameraOptions options;
  options.name = "cam0";
  options.device = "user-space";
  options.size = {64, 48};
  options.fps = 60;
  return V4l2Camera(options, std::make_unique<UserSpaceV4l2Device>(source), clock);
}

TEST(UserSpaceV4l2Device, V4l2CameraNegotiatesGreyAndReadsTheSourcesFramesTimesAndGaps) {
  SteppedClock clock(5'000'000'000);
  PatternSource source(clock);
  source.skip = {3, 4};
  V4l2Camera camera = camera_over(source, clock);
  ASSERT_TRUE(camera.start());
  EXPECT_EQ(camera.format().fourcc, V4L2_PIX_FMT_GREY);
  EXPECT_DOUBLE_EQ(camera.fps(), 60);
  EXPECT_EQ(source.starts, 1);
  std::vector<uint64_t> sequences;
  for (int k = 0; k < 6; ++k) {
    auto frame = camera.next_frame();
    ASSERT_TRUE(frame) << frame.error().message;
    sequences.push_back(frame->sequence);
    EXPECT_NEAR(static_cast<double>(frame->timestamp), static_cast<double>(source.last_timestamp), 1000) << "the source's time, in whole microseconds";
    const uint64_t s = frame->sequence;
    EXPECT_EQ(frame->image.at<uint8_t>(0, 0), static_cast<uint8_t>(s * 7));
    EXPECT_EQ(frame->image.at<uint8_t>(47, 63), static_cast<uint8_t>(s * 7 + 63 + 47)) << "the last pixel, past the row padding";
  }
  EXPECT_EQ(sequences, (std::vector<uint64_t>{0, 1, 2, 5, 6, 7})) << "the source's dropped frames are a gap";
  camera.stop();
  EXPECT_EQ(source.stops, 1);
}

// A profile goes through V4L2's controls: auto modes off, the exposure in 100 us steps and
// the gain in the device's hundredths reach the source; the values come back as read, before
// the camera opens (kept) and while it streams (at once).
TEST(UserSpaceV4l2Device, ControlProfilesReachTheSourceThroughTheV4l2Controls) {
  SteppedClock clock;
  PatternSource source(clock);
  V4l2Camera camera = camera_over(source, clock);
  ASSERT_TRUE(camera.set_controls({4000, 150}));
  EXPECT_TRUE(source.controls.empty()) << "not open: nothing set yet";
  ASSERT_TRUE(camera.start());
  ASSERT_EQ(source.controls.size(), 1u);
  EXPECT_DOUBLE_EQ(source.controls[0].exposure_us, 4000);
  EXPECT_DOUBLE_EQ(*source.controls[0].gain, 1.5);
  // While streaming, at once, and read back as the driver clamped it (at most 1 s).
  auto applied = camera.set_controls({5'000'000, std::nullopt});
  ASSERT_TRUE(applied) << applied.error().message;
  EXPECT_DOUBLE_EQ(applied->exposure_us, 1'000'000);
  EXPECT_FALSE(applied->gain);
  EXPECT_DOUBLE_EQ(source.controls.back().exposure_us, 1'000'000);
}

TEST(UserSpaceV4l2Device, AnswersAsADriverDoesToWhatItDoesNotHave) {
  SteppedClock clock;
  PatternSource source(clock);
  UserSpaceV4l2Device device(source);
  v4l2_capability cap{};
  EXPECT_EQ(device.ioctl(VIDIOC_QUERYCAP, &cap), -1) << "closed";
  EXPECT_EQ(errno, EBADF);
  ASSERT_EQ(device.open("x"), 0);
  v4l2_fmtdesc second{};
  second.index = 1;
  EXPECT_EQ(device.ioctl(VIDIOC_ENUM_FMT, &second), -1) << "one format";
  EXPECT_EQ(errno, EINVAL);
  v4l2_requestbuffers request{};
  request.count = 4;
  request.memory = V4L2_MEMORY_MMAP;
  EXPECT_EQ(device.ioctl(VIDIOC_REQBUFS, &request), -1) << "buffers before a format";
  v4l2_buffer buffer{};
  EXPECT_EQ(device.ioctl(VIDIOC_DQBUF, &buffer), -1) << "not streaming";
  EXPECT_EQ(device.ioctl(VIDIOC_G_INPUT, &buffer), -1);
  EXPECT_EQ(errno, ENOTTY);
}

}  // namespace
}  // namespace touchshell::hw
