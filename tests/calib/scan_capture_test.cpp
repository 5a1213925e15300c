// The scan's capture sequencer against plain fake devices: the scan's control profile is
// locked before the first frame is read and the sensing one put back at the end, also when
// the capture fails half way.
#include "touchshell/calib/scan_capture.h"

#include <gtest/gtest.h>

namespace touchshell::calib {
namespace {

// A projector whose light the camera sees at once: each frame is the last image's mean.
struct Light {
  double level = 0;
};

class FakeProjector final : public ProjectorOutput {
 public:
  explicit FakeProjector(Light& light) : light_(light) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return {32, 16}; }
  double refresh_hz() const override { return 60; }
  Status show(const cv::Mat& image) override {
    if (++shown == fail_at) return make_error("projector proj0: the display went away");
    light_.level = cv::mean(image)[0];
    return {};
  }
  int shown = 0, fail_at = -1;

 private:
  Light& light_;
  std::string name_ = "proj0";
};

class FakeCamera final : public CameraSource {
 public:
  explicit FakeCamera(Light& light) : light_(light) {}
  const std::string& name() const override { return name_; }
  ImageSize size() const override { return {8, 8}; }
  double fps() const override { return 60; }
  Status start() override { return {}; }
  void stop() override {}
  Result<Frame> next_frame() override {
    frames_at_exposure.push_back(exposure_us);
    Frame f;
    f.sequence = sequence_++;
    f.image = cv::Mat(8, 8, CV_8UC1, cv::Scalar(light_.level));
    return f;
  }
  Result<CameraControls> set_controls(const CameraControls& c) override {
    exposure_us = c.exposure_us;
    return c;
  }
  double exposure_us = 0;
  std::vector<double> frames_at_exposure;  // the exposure each frame was taken at

 private:
  Light& light_;
  std::string name_ = "cam0";
  uint64_t sequence_ = 0;
};

struct Bench {
  Light light;
  FakeProjector projector{light};
  FakeCamera camera{light};
  std::vector<CameraSource*> cameras{&camera};
  ScanCaptureOptions options;
  std::vector<Pattern> patterns;
  Bench() {
    CameraConfig config;
    config.name = "cam0";
    config.controls.sensing = CameraControls{3000, std::nullopt};
    config.controls.scan = CameraControls{9000, std::nullopt};
    options.profiles = {config};
    for (int k = 0; k < 3; ++k) patterns.push_back({PatternKind::full, 0, 0, false, "p" + std::to_string(k), cv::Mat(16, 32, CV_8UC1, cv::Scalar(200))});
  }
};

TEST(CapturePatterns, LocksTheScanExposureForEveryFrameAndPutsTheSensingOneBack) {
  Bench b;
  auto capture = capture_patterns(b.cameras, b.projector, {}, b.patterns, b.options, {});
  ASSERT_TRUE(capture) << capture.error().message;
  EXPECT_EQ(capture->images.size(), 3u);
  ASSERT_FALSE(b.camera.frames_at_exposure.empty());
  for (double e : b.camera.frames_at_exposure) EXPECT_EQ(e, 9000) << "a frame taken off the scan's exposure";
  EXPECT_EQ(b.camera.exposure_us, 3000) << "sensing's exposure is back";
}

TEST(CapturePatterns, PutsTheSensingExposureBackWhenTheCaptureFails) {
  Bench b;
  b.projector.fail_at = 4;  // black, white, then the first two patterns; the second fails
  auto capture = capture_patterns(b.cameras, b.projector, {}, b.patterns, b.options, {});
  ASSERT_FALSE(capture);
  EXPECT_NE(capture.error().message.find("the display went away"), std::string::npos) << capture.error().message;
  EXPECT_EQ(b.camera.exposure_us, 3000);
}

}  // namespace
}  // namespace touchshell::calib
