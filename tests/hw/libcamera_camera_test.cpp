// LibcameraCamera against a constructed libcamera: a mono sensor that offers a raw and a
// processed stream, validates a configuration as a pipeline does (and can be told to adjust
// it), completes requests one frame period apart with a sensor timestamp and metadata,
// applies the controls riding on a request a few frames later (as a sensor's control delay
// does), clamps the exposure to its range, can skip frames, and can be unplugged and come
// back.
#include "touchshell/hw/libcamera_camera.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>
#include <map>
#include <set>

namespace touchshell::hw {
namespace {

constexpr Nanoseconds kPeriod = 16'666'667;  // 60 fps

struct FakeSensor {
  explicit FakeSensor(SteppedClock& c) : clock(c) {
    info.id = "/base/axi/pcie@120000/rp1/i2c@88000/ov9281@60";
    info.model = "ov9281";
    info.location = "external";
    info.raw = {{"R10_CSI2P", {{640, 400}, {1280, 800}}}};
    info.processed = {{"YUV420", {{640, 400}, {1280, 800}}}};
    info.controls = {{"ExposureTime", "29", "15000"}, {"AnalogueGain", "1.0", "15.5"}, {"AeEnable", "false", "true"},
                     {"FrameDurationLimits", "8333", "1000000"}};
  }
  std::vector<LibcameraCameraInfo> attached() const { return plugged ? std::vector{info} : std::vector<LibcameraCameraInfo>{}; }

  SteppedClock& clock;
  LibcameraCameraInfo info;
  bool plugged = true, busy = false;
  // What configure() grants: as asked unless told otherwise.
  std::optional<std::string> grant_format;
  std::optional<ImageSize> grant_size;
  unsigned grant_stride_padding = 0;
  int control_delay = 2;  // frames between the request carrying controls and the first frame with them
  std::set<uint32_t> skipped;  // sensor frames never delivered
  // The sensor's state: auto exposure until told.
  double exposure_us = 8000, gain = 1;
  std::vector<std::pair<uint32_t, LibcameraControlValues>> scheduled;  // applied from that frame on
  // What happened.
  std::vector<LibcameraStreamRequest> configured;
  std::vector<LibcameraControlValues> started_with;
  std::vector<Nanoseconds> lookups;  // when the camera looked for its camera
  int sessions_open = 0;
  bool session_lost = false;

  void apply(const LibcameraControlValues& v) {
    if (v.exposure_time_us) exposure_us = std::clamp<double>(*v.exposure_time_us, 29, 15000);
    if (v.analogue_gain) gain = *v.analogue_gain;
  }
  void unplug() {
    plugged = false;
    session_lost = true;
  }
};

// One grey level per frame, so that a test can tell the frames apart.
uint8_t level_of(uint32_t sequence) { return static_cast<uint8_t>(10 + sequence % 200); }

class FakeSession final : public LibcameraSession {
 public:
  explicit FakeSession(FakeSensor& s) : s_(s) {
    ++s_.sessions_open;
    s_.session_lost = false;
  }
  ~FakeSession() override { --s_.sessions_open; }

  Result<LibcameraStream> configure(const LibcameraStreamRequest& r) override {
    s_.configured.push_back(r);
    granted_ = {LibcameraValidation::valid, s_.grant_format.value_or(r.pixel_format), s_.grant_size.value_or(r.size), 0, r.buffers};
    if (granted_.pixel_format != r.pixel_format || granted_.size != r.size || s_.grant_stride_padding) granted_.validation = LibcameraValidation::adjusted;
    const unsigned line = granted_.pixel_format == "R10_CSI2P" ? (granted_.size.width + 3) / 4 * 5 : granted_.size.width;
    granted_.stride = line + s_.grant_stride_padding;
    buffers_.assign(granted_.buffers, std::vector<uint8_t>(static_cast<size_t>(granted_.stride) * granted_.size.height * 3 / 2));
    tags_.assign(granted_.buffers, 0);
    controls_.assign(granted_.buffers, std::nullopt);
    return granted_;
  }
  Status start(const LibcameraControlValues& controls) override {
    s_.started_with.push_back(controls);
    s_.apply(controls);
    next_start_ = s_.clock.now();
    for (unsigned i = 0; i < granted_.buffers; ++i) queued_.push_back(i);
    return {};
  }
  Status queue(unsigned request, const LibcameraControlValues* controls, uint64_t tag) override {
    if (request >= buffers_.size()) return make_error("no such request");
    tags_[request] = tag;
    controls_[request] = controls ? std::optional(*controls) : std::nullopt;
    queued_.push_back(request);
    return {};
  }
  Result<std::optional<LibcameraCompletion>> wait(Nanoseconds timeout) override {
    if (s_.session_lost) return make_error("libcamera reports the camera disconnected");
    if (queued_.empty()) {
      s_.clock.advance(timeout);
      return std::optional<LibcameraCompletion>{};
    }
    // The sensor runs on whether or not a frame is delivered.
    while (s_.skipped.count(sequence_)) {
      ++sequence_;
      next_start_ += kPeriod;
    }
    for (auto it = s_.scheduled.begin(); it != s_.scheduled.end();) {
      if (it->first <= sequence_) {
        s_.apply(it->second);
        it = s_.scheduled.erase(it);
      } else {
        ++it;
      }
    }
    const unsigned r = queued_.front();
    queued_.pop_front();
    const Nanoseconds start = next_start_;
    next_start_ += kPeriod;
    s_.clock.sleep_until(start + kPeriod);  // the frame is read out by then
    if (controls_[r]) s_.scheduled.push_back({sequence_ + static_cast<uint32_t>(s_.control_delay), *controls_[r]});
    LibcameraCompletion c;
    c.request = r;
    c.controls_tag = tags_[r];
    c.sequence = sequence_;
    c.buffer_timestamp_ns = static_cast<uint64_t>(start + kPeriod);
    c.metadata.sensor_timestamp_ns = start;
    c.metadata.exposure_time_us = static_cast<int32_t>(s_.exposure_us);
    c.metadata.analogue_gain = static_cast<float>(s_.gain);
    // The picture: one level, in the high bits of the packed format or the luma plane.
    std::vector<uint8_t>& b = buffers_[r];
    std::fill(b.begin(), b.end(), 0);
    for (int y = 0; y < granted_.size.height; ++y) {
      uint8_t* row = b.data() + static_cast<size_t>(granted_.stride) * y;
      for (int x = 0; x < granted_.size.width; ++x) {
        row[granted_.pixel_format == "R10_CSI2P" ? x / 4 * 5 + x % 4 : x] = level_of(sequence_);
      }
    }
    c.plane = b;
    ++sequence_;
    return std::optional<LibcameraCompletion>{c};
  }

 private:
  FakeSensor& s_;
  LibcameraStream granted_;
  std::vector<std::vector<uint8_t>> buffers_;
  std::vector<uint64_t> tags_;
  std::vector<std::optional<LibcameraControlValues>> controls_;
  std::deque<unsigned> queued_;
  uint32_t sequence_ = 0;
  Nanoseconds next_start_ = 0;
};

class FakeLibcamera final : public LibcameraSystem {
 public:
  explicit FakeLibcamera(FakeSensor& s) : s_(s) {}
  std::vector<LibcameraCameraInfo> cameras() override {
    s_.lookups.push_back(s_.clock.now());
    return s_.attached();
  }
  Result<std::unique_ptr<LibcameraSession>> acquire(const std::string& id) override {
    if (!s_.plugged || id != s_.info.id) return make_error("no such camera");
    if (s_.busy) return make_error("another program has it");
    return std::unique_ptr<LibcameraSession>(std::make_unique<FakeSession>(s_));
  }

 private:
  FakeSensor& s_;
};

LibcameraCameraOptions options(std::string name, std::string device, ImageSize size) {
  LibcameraCameraOptions o;
  o.name = std::move(name);
  o.device = std::move(device);
  o.size = size;
  o.fps = 60;
  return o;
}

struct Bench {
  SteppedClock clock{1'000'000'000};
  FakeSensor sensor{clock};
  LibcameraCamera camera;
  explicit Bench(std::string device = "ov9281", ImageSize size = {640, 400})
      : camera(options("cam0", std::move(device), size), std::make_shared<FakeLibcamera>(sensor), clock) {}
};

TEST(LibcameraCamera, StartsTheRawGreyWithTheProfileAndDeliversItsFramesAtMidExposure) {
  Bench b;
  ASSERT_TRUE(b.camera.set_controls({2500, 2.0}));  // before start: sent with it
  ASSERT_TRUE(b.camera.start());
  ASSERT_EQ(b.sensor.configured.size(), 1u);
  EXPECT_EQ(b.sensor.configured[0].role, LibcameraRole::raw);
  EXPECT_EQ(b.sensor.configured[0].pixel_format, "R10_CSI2P");
  EXPECT_EQ(b.sensor.configured[0].size, (ImageSize{640, 400}));
  ASSERT_EQ(b.sensor.started_with.size(), 1u);
  const LibcameraControlValues& sent = b.sensor.started_with[0];
  EXPECT_EQ(sent.ae_enable, false);
  EXPECT_EQ(sent.exposure_time_us, 2500);
  EXPECT_FLOAT_EQ(sent.analogue_gain.value_or(0), 2.0f);
  EXPECT_EQ(sent.frame_duration_limits_us, (std::pair<int64_t, int64_t>{16667, 16667}));

  const Nanoseconds first_start = b.clock.now();
  for (uint64_t i = 0; i < 3; ++i) {
    auto frame = b.camera.next_frame();
    ASSERT_TRUE(frame) << frame.error().message;
    EXPECT_EQ(frame->sequence, i);
    ASSERT_EQ(frame->image.type(), CV_8UC1);
    ASSERT_EQ(frame->image.size(), cv::Size(640, 400));
    EXPECT_EQ(frame->image.at<uint8_t>(399, 639), level_of(static_cast<uint32_t>(i)));
    EXPECT_EQ(frame->timestamp, first_start + static_cast<Nanoseconds>(i) * kPeriod + 1'250'000);  // + half of 2.5 ms
  }
  ASSERT_TRUE(b.camera.controls_applied());
  EXPECT_EQ(b.camera.controls_applied()->exposure_us, 2500);
  EXPECT_EQ(b.camera.frames_dropped(), 0u);
}

TEST(LibcameraCamera, AStreamAdjustedToAnotherGreyAndStrideIsReadThroughTheAdjustment) {
  Bench b;
  b.sensor.info.raw.clear();  // a sensor whose raw stream is not grey: the ISP's YUV
  b.sensor.grant_format = "NV12";
  b.sensor.grant_stride_padding = 64;
  ASSERT_TRUE(b.camera.start());
  EXPECT_EQ(b.sensor.configured[0].pixel_format, "YUV420");
  ASSERT_TRUE(b.camera.stream_granted());
  EXPECT_EQ(b.camera.stream_granted()->pixel_format, "NV12");
  EXPECT_EQ(b.camera.stream_granted()->stride, 640u + 64u);
  auto frame = b.camera.next_frame();
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_EQ(cv::countNonZero(frame->image != level_of(0)), 0);  // no padding byte in the picture
}

TEST(LibcameraCamera, AStreamAdjustedToAnotherSizeOrABusyCameraFailsToStartSayingSo) {
  Bench resized;
  resized.sensor.grant_size = ImageSize{1280, 800};
  const auto s = resized.camera.start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("libcamera adjusted it to R10_CSI2P 1280x800"), std::string::npos) << s.error().message;
  EXPECT_EQ(resized.sensor.sessions_open, 0);  // released again

  Bench busy;
  busy.sensor.busy = true;
  const auto b = busy.camera.start();
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("cannot acquire it: another program has it"), std::string::npos) << b.error().message;

  Bench wrong_size("ov9281", {640, 480});
  const auto w = wrong_size.camera.start();
  ASSERT_FALSE(w);
  EXPECT_NE(w.error().message.find("no grey or YUV stream at the board's 640x480"), std::string::npos) << w.error().message;
}

TEST(LibcameraCamera, SequenceGapsAreCountedAsDroppedFrames) {
  Bench b;
  b.sensor.skipped = {2, 3};
  ASSERT_TRUE(b.camera.start());
  std::vector<uint64_t> sequences;
  for (int i = 0; i < 4; ++i) {
    auto frame = b.camera.next_frame();
    ASSERT_TRUE(frame) << frame.error().message;
    sequences.push_back(frame->sequence);
  }
  EXPECT_EQ(sequences, (std::vector<uint64_t>{0, 1, 4, 5}));
  EXPECT_EQ(b.camera.frames_dropped(), 2u);
}

TEST(LibcameraCamera, ControlsSetWhileStreamingAreReadBackFromTheFramesThatShowThemApplied) {
  Bench b;
  ASSERT_TRUE(b.camera.start());
  ASSERT_TRUE(b.camera.next_frame());
  EXPECT_FALSE(b.camera.controls_applied());  // no profile asked: nothing to compare with
  auto applied = b.camera.set_controls({2500, 4.0});
  ASSERT_TRUE(applied) << applied.error().message;
  EXPECT_EQ(applied->exposure_us, 2500);  // the sensor's delay was waited out
  EXPECT_EQ(applied->gain, 4.0);
  EXPECT_EQ(b.sensor.exposure_us, 2500);
  // The frames read meanwhile go on to sensing, newest first kept.
  auto next = b.camera.next_frame();
  ASSERT_TRUE(next);
  EXPECT_EQ(b.camera.controls_applied()->exposure_us, 2500);

  // Past the sensor's range: what it really applies comes back.
  applied = b.camera.set_controls({30'000, 4.0});
  ASSERT_TRUE(applied) << applied.error().message;
  EXPECT_EQ(applied->exposure_us, 15'000);

  // A control the camera lacks: an error, and the camera is left as it was.
  Bench no_gain;
  no_gain.sensor.info.controls.erase(no_gain.sensor.info.controls.begin() + 1);
  ASSERT_TRUE(no_gain.camera.start());
  ASSERT_TRUE(no_gain.camera.next_frame());
  const auto refused = no_gain.camera.set_controls({2500, 4.0});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("has no AnalogueGain control"), std::string::npos);
  EXPECT_EQ(no_gain.sensor.exposure_us, 8000);
  ASSERT_TRUE(no_gain.camera.next_frame());
}

TEST(LibcameraCamera, ACameraThatDisappearsIsReopenedWithAGrowingPauseKeepingTheSequenceGap) {
  Bench b;
  ASSERT_TRUE(b.camera.set_controls({2500, std::nullopt}));
  ASSERT_TRUE(b.camera.start());
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(b.camera.next_frame());
  const Nanoseconds unplugged_at = b.clock.now();
  b.sensor.unplug();
  const auto lost = b.camera.next_frame();
  ASSERT_FALSE(lost);
  EXPECT_NE(lost.error().message.find("camera cam0 ('/base/axi/pcie@120000/rp1/i2c@88000/ov9281@60'): disconnected"), std::string::npos)
      << lost.error().message;
  EXPECT_EQ(b.sensor.sessions_open, 0);  // released
  const size_t lookups_before = b.sensor.lookups.size();
  while (b.clock.now() < unplugged_at + 3'000'000'000) {
    const auto away = b.camera.next_frame();
    ASSERT_FALSE(away);
  }
  // Tries at 0.1, 0.3, 0.7, 1.5 and 2.5 s after the loss: a doubling pause up to 2 s.
  std::vector<Nanoseconds> tries(b.sensor.lookups.begin() + static_cast<long>(lookups_before), b.sensor.lookups.end());
  ASSERT_GE(tries.size(), 4u);
  for (size_t i = 2; i < tries.size(); ++i) EXPECT_GE(tries[i] - tries[i - 1], tries[i - 1] - tries[i - 2]);
  EXPECT_LE(tries.size(), 6u);

  b.sensor.plugged = true;
  Result<Frame> back = make_error("not yet");
  for (int i = 0; i < 20 && !back; ++i) back = b.camera.next_frame();
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(b.camera.reconnects(), 1);
  // The sequence jumps by the frames the time away held; the profile was sent again.
  const auto expected = static_cast<uint64_t>((back->timestamp - unplugged_at) / kPeriod);
  EXPECT_NEAR(static_cast<double>(back->sequence), 2.0 + static_cast<double>(expected), 1.5);
  ASSERT_EQ(b.sensor.started_with.size(), 2u);
  EXPECT_EQ(b.sensor.started_with[1].exposure_time_us, 2500);
}

TEST(LibcameraCamera, ACameraNotThereAtStartStartsAwayAndIsOpenedWhenItComes) {
  Bench b;
  b.sensor.plugged = false;
  ASSERT_TRUE(b.camera.start());
  EXPECT_FALSE(b.camera.next_frame());
  b.sensor.plugged = true;
  Result<Frame> frame = make_error("not yet");
  for (int i = 0; i < 20 && !frame; ++i) frame = b.camera.next_frame();
  ASSERT_TRUE(frame) << frame.error().message;
  EXPECT_EQ(frame->sequence, 0u);
  EXPECT_EQ(b.camera.reconnects(), 0);  // never had it
  b.camera.stop();
  EXPECT_EQ(b.sensor.sessions_open, 0);
}

TEST(LibcameraCamera, ANameThatFitsTwoCamerasIsABoardErrorNotACameraToWaitFor) {
  Bench b;
  LibcameraCameraInfo second = b.sensor.info;
  second.id = "/base/axi/pcie@120000/rp1/i2c@80000/ov9281@60";
  struct TwoCameras final : LibcameraSystem {
    std::vector<LibcameraCameraInfo> list;
    std::vector<LibcameraCameraInfo> cameras() override { return list; }
    Result<std::unique_ptr<LibcameraSession>> acquire(const std::string&) override { return make_error("unused"); }
  };
  auto system = std::make_shared<TwoCameras>();
  system->list = {b.sensor.info, second};
  LibcameraCamera camera(options("cam1", "ov9281", {640, 400}), system, b.clock);
  const auto s = camera.start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("2 cameras are 'ov9281'"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace touchshell::hw
