#include "touchshell/hw/v4l2_format.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace touchshell::hw {
namespace {

// What a typical USB UVC camera offers: MJPEG at every size, YUYV only slowly at the big ones.
std::vector<OfferedFormat> uvc_camera() {
  return {
      {V4L2_PIX_FMT_MJPEG, {{{640, 480}, {30, 60, 120}}, {{1280, 720}, {30, 60}}}},
      {V4L2_PIX_FMT_YUYV, {{{640, 480}, {15, 30}}, {{1280, 720}, {10}}}},
  };
}

TEST(ChooseFormat, PrefersTheBestPixelFormatAtTheBoardsSizeAndTheNearestRateNotBelowIt) {
  auto c = choose_format(uvc_camera(), {640, 480}, 30, "cam0");
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->fourcc, V4L2_PIX_FMT_YUYV) << "luma needs no decode";
  EXPECT_DOUBLE_EQ(c->fps, 30);
  EXPECT_EQ(c->size.width, 640);
}

TEST(ChooseFormat, TheBoardsRateBeatsASavedDecodeAndTheFastestWinsWhenNoneReachesIt) {
  // YUYV tops out at 30 fps at 640x480: MJPEG reaches 50, at its nearest rate above.
  auto fast = choose_format(uvc_camera(), {640, 480}, 50, "cam0");
  ASSERT_TRUE(fast);
  EXPECT_EQ(fast->fourcc, V4L2_PIX_FMT_MJPEG);
  EXPECT_DOUBLE_EQ(fast->fps, 60);
  // Nothing reaches 200: the fastest, MJPEG at 120.
  auto fastest = choose_format(uvc_camera(), {640, 480}, 200, "cam0");
  ASSERT_TRUE(fastest);
  EXPECT_EQ(fastest->fourcc, V4L2_PIX_FMT_MJPEG);
  EXPECT_DOUBLE_EQ(fastest->fps, 120);
  // Neither reaches 60 and their rates are equal: the better format wins.
  std::vector<OfferedFormat> equal{{V4L2_PIX_FMT_MJPEG, {{{640, 480}, {30}}}}, {V4L2_PIX_FMT_YUYV, {{{640, 480}, {30}}}}};
  EXPECT_EQ(choose_format(equal, {640, 480}, 60, "cam0")->fourcc, V4L2_PIX_FMT_YUYV);
}

TEST(ChooseFormat, AContinuousRangeIsClampedToItsEnds) {
  std::vector<OfferedFormat> offered{{V4L2_PIX_FMT_GREY, {{{640, 480}, {1, 90}, true}}}};
  EXPECT_DOUBLE_EQ(choose_format(offered, {640, 480}, 60, "cam0")->fps, 60);
  EXPECT_DOUBLE_EQ(choose_format(offered, {640, 480}, 200, "cam0")->fps, 90);
}

TEST(ChooseFormat, TheErrorNamesTheCameraAndListsWhatItOffers) {
  auto c = choose_format(uvc_camera(), {800, 600}, 60, "cam2 (/dev/video4)");
  ASSERT_FALSE(c);
  const std::string& m = c.error().message;
  EXPECT_NE(m.find("cam2 (/dev/video4)"), std::string::npos) << m;
  EXPECT_NE(m.find("800x600"), std::string::npos) << m;
  EXPECT_NE(m.find("MJPG 1280x720 at 30 60 fps"), std::string::npos) << m;
  EXPECT_NE(m.find("YUYV 640x480 at 15 30 fps"), std::string::npos) << m;
}

TEST(ChooseFormat, AFormatThisBuildCannotConvertIsNotChosen) {
  std::vector<OfferedFormat> offered{{V4L2_PIX_FMT_RGB24, {{{640, 480}, {60}}}}};
  EXPECT_FALSE(choose_format(offered, {640, 480}, 60, "cam0"));
}

TEST(FourccName, SpellsTheFourCharacters) {
  EXPECT_EQ(fourcc_name(V4L2_PIX_FMT_YUYV), "YUYV");
  EXPECT_EQ(fourcc_name(V4L2_PIX_FMT_GREY), "GREY");
  EXPECT_EQ(fourcc_name(V4L2_PIX_FMT_Y10), "Y10");
}

TEST(ToGrey, TakesTheLumaOfYuyvAndUyvyWithTheDriversStride) {
  const ImageSize size{4, 2};
  const uint32_t stride = 12;  // 8 bytes of pixels, 4 of padding
  std::vector<uint8_t> yuyv(stride * 2, 0xEE), uyvy(stride * 2, 0xEE);
  for (int y = 0; y < 2; ++y) {
    for (int x = 0; x < 4; ++x) {
      const uint8_t luma = static_cast<uint8_t>(10 * y + x);
      yuyv[stride * y + 2 * x] = luma;
      yuyv[stride * y + 2 * x + 1] = 128;
      uyvy[stride * y + 2 * x] = 128;
      uyvy[stride * y + 2 * x + 1] = luma;
    }
  }
  for (auto [fourcc, bytes] : {std::pair{V4L2_PIX_FMT_YUYV, &yuyv}, std::pair{V4L2_PIX_FMT_UYVY, &uyvy}}) {
    auto grey = to_grey(fourcc, *bytes, size, stride);
    ASSERT_TRUE(grey) << grey.error().message;
    for (int y = 0; y < 2; ++y) {
      for (int x = 0; x < 4; ++x) EXPECT_EQ(grey->at<uint8_t>(y, x), 10 * y + x) << fourcc_name(fourcc);
    }
  }
}

TEST(ToGrey, ScalesTenAndSixteenBitGreysToEightBits) {
  const std::vector<uint8_t> y10{0xFF, 0x03, 0x00, 0x02};  // 1023, 512 (little-endian)
  auto g10 = to_grey(V4L2_PIX_FMT_Y10, y10, {2, 1}, 0);
  ASSERT_TRUE(g10);
  EXPECT_EQ(g10->at<uint8_t>(0, 0), 255);
  EXPECT_EQ(g10->at<uint8_t>(0, 1), 128);
  const std::vector<uint8_t> y16{0x00, 0x80};  // 32768
  EXPECT_EQ(to_grey(V4L2_PIX_FMT_Y16, y16, {1, 1}, 0)->at<uint8_t>(0, 0), 128);
}

TEST(ToGrey, TakesTheHighBytesOfMipiPackedGreysWithTheStride) {
  // Y10P: 4 pixels in 5 bytes (their high 8 bits, then one byte of their low bits); 6
  // pixels need two groups. Two rows with a stride of 12 bytes.
  const std::vector<uint8_t> y10p{10, 20, 30, 40, 0xFF, 50, 60, 0, 0, 0xFF, 0xEE, 0xEE,
                                  11, 21, 31, 41, 0xFF, 51, 61, 0, 0, 0xFF, 0xEE, 0xEE};
  auto g10 = to_grey(V4L2_PIX_FMT_Y10P, y10p, {6, 2}, 12);
  ASSERT_TRUE(g10) << g10.error().message;
  EXPECT_EQ(g10->at<uint8_t>(0, 3), 40);
  EXPECT_EQ(g10->at<uint8_t>(0, 4), 50);
  EXPECT_EQ(g10->at<uint8_t>(1, 5), 61);
  EXPECT_FALSE(to_grey(V4L2_PIX_FMT_Y10P, y10p, {6, 2}, 8));  // a line of 6 needs 10 bytes
  // Y12P: 2 pixels in 3 bytes.
  const std::vector<uint8_t> y12p{100, 200, 0xFF, 150, 0, 0xFF};
  auto g12 = to_grey(v4l2_fourcc('Y', '1', '2', 'P'), y12p, {3, 1}, 0);
  ASSERT_TRUE(g12) << g12.error().message;
  EXPECT_EQ(g12->at<uint8_t>(0, 0), 100);
  EXPECT_EQ(g12->at<uint8_t>(0, 1), 200);
  EXPECT_EQ(g12->at<uint8_t>(0, 2), 150);
}

TEST(ToGrey, DecodesMjpegAndRefusesShortOrUndecodableBuffers) {
  cv::Mat picture(48, 64, CV_8UC1);
  cv::randu(picture, 0, 255);
  cv::GaussianBlur(picture, picture, {5, 5}, 2);
  std::vector<uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", picture, jpeg, {cv::IMWRITE_JPEG_QUALITY, 95}));
  auto decoded = to_grey(V4L2_PIX_FMT_MJPEG, jpeg, {64, 48}, 0);
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_LT(cv::norm(*decoded, picture, cv::NORM_INF), 20) << "JPEG is lossy, but not that lossy";
  EXPECT_FALSE(to_grey(V4L2_PIX_FMT_MJPEG, jpeg, {640, 480}, 0)) << "another size than the board's";
  std::vector<uint8_t> garbage(100, 7);
  EXPECT_FALSE(to_grey(V4L2_PIX_FMT_MJPEG, garbage, {64, 48}, 0));
  const std::vector<uint8_t> short_buffer(10);
  auto s = to_grey(V4L2_PIX_FMT_GREY, short_buffer, {4, 4}, 0);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("needs 16"), std::string::npos) << s.error().message;
}

TEST(CaptureTime, MovesMonotonicStampsToMidExposureAndReplacesOthersByTheDequeueTime) {
  const Nanoseconds period = 10'000'000;
  const BufferTime eof{5, 250'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_EOF};
  EXPECT_EQ(capture_time(eof, period, 0), 5'250'000'000 - 5'000'000);
  const BufferTime soe{5, 250'000, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC | V4L2_BUF_FLAG_TSTAMP_SRC_SOE};
  EXPECT_EQ(capture_time(soe, period, 0), 5'250'000'000 + 5'000'000);
  const BufferTime unknown{1, 0, V4L2_BUF_FLAG_TIMESTAMP_UNKNOWN};
  EXPECT_EQ(capture_time(unknown, period, 9'000'000'000), 9'000'000'000 - period);
}

}  // namespace
}  // namespace touchshell::hw
