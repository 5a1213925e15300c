// The pure half of libcamera capture, with constructed camera descriptions: which camera a
// board names, which stream is asked for, what an adjusted stream may be, the control
// mapping and its read-back, capture times and sequence gaps.
#include "touchshell/hw/libcamera_stream.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

namespace touchshell::hw {
namespace {

LibcameraCameraInfo ov9281(std::string id) {
  LibcameraCameraInfo c;
  c.id = std::move(id);
  c.model = "ov9281";
  c.location = "external";
  c.raw = {{"R10_CSI2P", {{1280, 800}, {640, 400}}}, {"R8", {{1280, 800}}}};
  c.processed = {{"YUV420", {{1280, 800}, {640, 400}}}, {"XRGB8888", {{640, 400}}}};
  c.controls = {{"ExposureTime", "29", "66666"}, {"AnalogueGain", "1.0", "15.5"}, {"AeEnable", "false", "true"},
                {"FrameDurationLimits", "8333", "1000000"}};
  return c;
}

TEST(FindLibcameraCamera, ByIdByTheOnlyOneOfAModelOrByItsPlaceInIdOrder) {
  LibcameraCameraInfo imx = ov9281("/base/i2c@70000/imx708@1a");
  imx.model = "imx708";
  const std::vector<LibcameraCameraInfo> cameras = {ov9281("/base/i2c@88000/ov9281@60"), imx, ov9281("/base/i2c@80000/ov9281@60")};
  EXPECT_EQ(find_libcamera_camera(cameras, "/base/i2c@88000/ov9281@60", "cam0")->id, "/base/i2c@88000/ov9281@60");
  EXPECT_EQ(find_libcamera_camera(cameras, "imx708", "cam0")->id, "/base/i2c@70000/imx708@1a");
  EXPECT_EQ(find_libcamera_camera(cameras, "ov9281#0", "cam0")->id, "/base/i2c@80000/ov9281@60");  // id order, not list order
  EXPECT_EQ(find_libcamera_camera(cameras, "ov9281#1", "cam0")->id, "/base/i2c@88000/ov9281@60");

  const auto ambiguous = find_libcamera_camera(cameras, "ov9281", "cam1");
  ASSERT_FALSE(ambiguous);
  EXPECT_NE(ambiguous.error().message.find("camera cam1: 2 cameras are 'ov9281'"), std::string::npos) << ambiguous.error().message;
  EXPECT_NE(ambiguous.error().message.find("ov9281#0 to ov9281#1"), std::string::npos);
  const auto past = find_libcamera_camera(cameras, "ov9281#2", "cam1");
  ASSERT_FALSE(past);
  EXPECT_NE(past.error().message.find("asks for camera 2 of model 'ov9281', and there are 2"), std::string::npos) << past.error().message;
  const auto none = find_libcamera_camera(cameras, "ov7251", "cam2");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no libcamera camera 'ov7251'"), std::string::npos);
  EXPECT_NE(none.error().message.find("'/base/i2c@70000/imx708@1a' (imx708, external)"), std::string::npos) << none.error().message;
  EXPECT_NE(find_libcamera_camera({}, "ov9281", "cam0").error().message.find("libcamera finds no cameras on this machine"), std::string::npos);
  EXPECT_NE(find_libcamera_camera(cameras, "ov9281#x", "cam0").error().message.find("after '#'"), std::string::npos);
}

TEST(ChooseLibcameraStream, TheRawGreyFirstThenTheProcessedLumaAtTheBoardsSizeOnly) {
  LibcameraCameraInfo camera = ov9281("id");
  auto chosen = choose_libcamera_stream(camera, {1280, 800}, 4, "cam0");
  ASSERT_TRUE(chosen) << chosen.error().message;
  EXPECT_EQ(chosen->role, LibcameraRole::raw);
  EXPECT_EQ(chosen->pixel_format, "R8");  // 8-bit before the packed 10-bit
  EXPECT_EQ(chosen->size, (ImageSize{1280, 800}));
  EXPECT_EQ(chosen->buffers, 4u);
  // At 640x400 the raw stream has only the packed format.
  chosen = choose_libcamera_stream(camera, {640, 400}, 4, "cam0");
  ASSERT_TRUE(chosen);
  EXPECT_EQ(chosen->pixel_format, "R10_CSI2P");
  // Without a raw grey (a colour sensor's raw stream is Bayer), the ISP's luma.
  camera.raw = {{"SBGGR10_CSI2P", {{640, 400}}}};
  chosen = choose_libcamera_stream(camera, {640, 400}, 4, "cam0");
  ASSERT_TRUE(chosen);
  EXPECT_EQ(chosen->role, LibcameraRole::processed);
  EXPECT_EQ(chosen->pixel_format, "YUV420");
  const auto none = choose_libcamera_stream(camera, {640, 480}, 4, "cam0");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no grey or YUV stream at the board's 640x480"), std::string::npos) << none.error().message;
  EXPECT_NE(none.error().message.find("raw SBGGR10_CSI2P 640x400, processed YUV420 1280x800 640x400"), std::string::npos)
      << none.error().message;
}

TEST(AcceptLibcameraStream, AnAdjustmentThatKeepsTheSizeIsLoggedAnyOtherIsAnError) {
  const LibcameraStreamRequest asked{LibcameraRole::processed, "YUV420", {640, 400}, 4};
  auto fine = accept_libcamera_stream(asked, {LibcameraValidation::valid, "YUV420", {640, 400}, 640, 4}, "cam0");
  ASSERT_TRUE(fine);
  EXPECT_EQ(*fine, "");
  auto adjusted = accept_libcamera_stream(asked, {LibcameraValidation::adjusted, "NV12", {640, 400}, 704, 6}, "cam0");
  ASSERT_TRUE(adjusted) << adjusted.error().message;
  EXPECT_EQ(*adjusted, "format NV12 for YUV420, 6 buffers for 4");
  EXPECT_EQ(*accept_libcamera_stream(asked, {LibcameraValidation::adjusted, "YUV420", {640, 400}, 704, 4}, "cam0"), "the stride or colour space");

  const auto resized = accept_libcamera_stream(asked, {LibcameraValidation::adjusted, "YUV420", {640, 480}, 640, 4}, "cam0");
  ASSERT_FALSE(resized);
  EXPECT_NE(resized.error().message.find("asked for processed YUV420 640x400, libcamera adjusted it to YUV420 640x480"), std::string::npos)
      << resized.error().message;
  const auto colour = accept_libcamera_stream(asked, {LibcameraValidation::adjusted, "XRGB8888", {640, 400}, 2560, 4}, "cam0");
  ASSERT_FALSE(colour);
  EXPECT_NE(colour.error().message.find("XRGB8888, which this backend cannot read as grey"), std::string::npos);
  EXPECT_FALSE(accept_libcamera_stream(asked, {LibcameraValidation::invalid, "", {}, 0, 0}, "cam0"));
}

TEST(LibcameraGreyFourcc, EachFormatsFirstPlaneAsTheV4l2LayoutToGreyReads) {
  EXPECT_EQ(libcamera_grey_fourcc("R8"), V4L2_PIX_FMT_GREY);
  EXPECT_EQ(libcamera_grey_fourcc("R10"), V4L2_PIX_FMT_Y10);
  EXPECT_EQ(libcamera_grey_fourcc("R10_CSI2P"), V4L2_PIX_FMT_Y10P);
  EXPECT_EQ(libcamera_grey_fourcc("NV12"), V4L2_PIX_FMT_GREY);  // its luma plane
  EXPECT_EQ(libcamera_grey_fourcc("YUYV"), V4L2_PIX_FMT_YUYV);
  EXPECT_EQ(libcamera_grey_fourcc("SBGGR10"), 0u);
  EXPECT_EQ(libcamera_grey_fourcc("XRGB8888"), 0u);
}

TEST(LibcameraControlsFor, TheProfileAsLibcameraControlsWithTheRateHeld) {
  const LibcameraCameraInfo camera = ov9281("id");
  const CameraControls profile{2500, 2.0};
  auto values = libcamera_controls_for(&profile, 60, camera, "cam0");
  ASSERT_TRUE(values) << values.error().message;
  EXPECT_EQ(values->ae_enable, false);
  EXPECT_FALSE(values->awb_enable);  // a mono sensor has no white balance to switch off
  EXPECT_EQ(values->exposure_time_us, 2500);
  EXPECT_FLOAT_EQ(*values->analogue_gain, 2.0f);
  EXPECT_EQ(values->frame_duration_limits_us, (std::pair<int64_t, int64_t>{16667, 16667}));
  // No profile: only the rate.
  values = libcamera_controls_for(nullptr, 30, camera, "cam0");
  ASSERT_TRUE(values);
  EXPECT_FALSE(values->exposure_time_us);
  EXPECT_EQ(values->frame_duration_limits_us->first, 33333);

  LibcameraCameraInfo fixed = camera;
  fixed.controls = {{"AnalogueGain", "1", "16"}};
  const auto no_exposure = libcamera_controls_for(&profile, 60, fixed, "cam0");
  ASSERT_FALSE(no_exposure);
  EXPECT_NE(no_exposure.error().message.find("has no ExposureTime control"), std::string::npos);
  fixed.controls = {{"ExposureTime", "1", "1000"}};
  EXPECT_NE(libcamera_controls_for(&profile, 60, fixed, "cam0").error().message.find("has no AnalogueGain control"), std::string::npos);
  const CameraControls bad_gain{2500, 0.0};
  EXPECT_NE(libcamera_controls_for(&bad_gain, 60, camera, "cam0").error().message.find("a multiplier"), std::string::npos);
}

TEST(AppliedControls, ReadBackFromTheMetadataAndSettledUpToTheSensorsSteps) {
  const CameraControls asked{2500, 2.0};
  EXPECT_FALSE(applied_controls({}, asked));  // no exposure reported
  LibcameraMetadata metadata;
  metadata.exposure_time_us = 2488;  // whole lines of 15.6 us
  metadata.analogue_gain = 2.0f;
  const auto applied = applied_controls(metadata, asked);
  ASSERT_TRUE(applied);
  EXPECT_EQ(applied->exposure_us, 2488);
  EXPECT_EQ(applied->gain, 2.0);
  EXPECT_TRUE(controls_settled(*applied, asked));
  EXPECT_FALSE(controls_settled({2000, 2.0}, asked));
  EXPECT_FALSE(controls_settled({2500, 1.0}, asked));
  EXPECT_TRUE(controls_settled({30, std::nullopt}, {15, std::nullopt}));  // within 20 us
}

TEST(LibcameraCaptureTime, TheSensorsStartOfExposurePlusHalfTheExposureElseTheBufferOrTheQueue) {
  const Nanoseconds period = 16'666'667;
  LibcameraMetadata metadata;
  metadata.sensor_timestamp_ns = 5'000'000'000;
  metadata.exposure_time_us = 2000;
  EXPECT_EQ(libcamera_capture_time(metadata, 5'020'000'000, period, 5'030'000'000), 5'001'000'000);
  metadata.exposure_time_us.reset();
  EXPECT_EQ(libcamera_capture_time(metadata, 5'020'000'000, period, 5'030'000'000), 5'000'000'000 + period / 2);
  metadata.sensor_timestamp_ns.reset();
  EXPECT_EQ(libcamera_capture_time(metadata, 5'020'000'000, period, 5'030'000'000), 5'020'000'000 - period / 2);
  EXPECT_EQ(libcamera_capture_time(metadata, 0, period, 5'030'000'000), 5'030'000'000 - period);
}

TEST(FramesMissed, CountsTheGapBetweenSequenceNumbersAlsoAcrossTheirWrap) {
  EXPECT_EQ(frames_missed(7, 8), 0u);
  EXPECT_EQ(frames_missed(7, 10), 2u);
  EXPECT_EQ(frames_missed(0xffffffffu, 1), 1u);
}

}  // namespace
}  // namespace touchshell::hw
