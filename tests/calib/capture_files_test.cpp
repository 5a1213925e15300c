// A scan's capture on disk and back, and captures in OpenCV's GrayCodePattern layout decoded
// as OpenCV decodes them: Gray-code frames formed by the sim rig, decoded by ours and by
// OpenCV's structured_light module (contrib, a comparison only: DESIGN.md §8).
#include "touchshell/calib/capture_files.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/structured_light/graycodepattern.hpp>

#include "test_support.h"
#include "touchshell/calib/gray_code.h"
#include "touchshell/sim/rig.h"

namespace touchshell::calib {
namespace {

// Camera 0 of the default sim head seeing every Gray-code pattern, as the scan captures them.
struct GrayCapture {
  ImageSize projector;
  std::vector<Pattern> patterns;
  ScanCapture capture;
};

const GrayCapture& gray_capture() {
  static const GrayCapture made = [] {
    GrayCapture g;
    auto board = load_board(testing::source_dir() / "board/sim");
    EXPECT_TRUE(board) << board.error().message;
    static SteppedClock clock;
    auto rig = sim::Rig::create(*board, clock);
    EXPECT_TRUE(rig) << rig.error().message;
    std::vector<CameraSource*> cameras = {(*rig)->camera_sources()[0]};
    EXPECT_TRUE(start_cameras(cameras));
    g.projector = (*rig)->projector().size();
    g.patterns = gray_code_patterns(g.projector);
    auto captured = capture_patterns(cameras, (*rig)->projector(), (*rig)->gpio_lines(), g.patterns, {}, {});
    EXPECT_TRUE(captured) << captured.error().message;
    g.capture = std::move(*captured);
    return g;
  }();
  return made;
}

TEST(ScanCaptureFiles, RoundTripKeepsEveryImageAndTheIndex) {
  const GrayCapture& g = gray_capture();
  testing::TempDir dir;
  SavedScanCapture saved{"gray", "proj0", g.projector, {"cam0"}, g.capture};
  ASSERT_TRUE(write_scan_capture(dir.path(), saved, g.patterns));
  EXPECT_TRUE(std::filesystem::exists(dir / "cam0/gray_u10.png"));
  auto back = read_scan_capture(dir.path());
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->strategy, "gray");
  EXPECT_EQ(back->projector, g.projector);
  EXPECT_EQ(back->cameras, std::vector<std::string>{"cam0"});
  EXPECT_EQ(back->capture.latency_frames, g.capture.latency_frames);
  EXPECT_EQ(back->capture.frames_per_pattern, g.capture.frames_per_pattern);
  ASSERT_EQ(back->capture.images.size(), g.patterns.size());
  for (const auto& [name, images] : g.capture.images) {
    ASSERT_EQ(back->capture.images.at(name).size(), 1u);
    EXPECT_EQ(cv::norm(back->capture.images.at(name)[0], images[0], cv::NORM_INF), 0) << name;  // lossless
    EXPECT_EQ(back->capture.timestamps.at(name), g.capture.timestamps.at(name)) << name;
  }
}

TEST(ScanCaptureFiles, AMissingImageOrAWrongIndexIsNamed) {
  const GrayCapture& g = gray_capture();
  testing::TempDir dir;
  ASSERT_TRUE(write_scan_capture(dir.path(), {"gray", "proj0", g.projector, {"cam0"}, g.capture}, g.patterns));
  std::filesystem::remove(dir / "cam0/gray_v3.png");
  auto missing = read_scan_capture(dir.path());
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("cam0/gray_v3.png: missing"), std::string::npos) << missing.error().message;
  testing::write_file(dir / "index.json", R"({"format": 1, "strategy": "stripes"})");
  auto strategy = read_scan_capture(dir.path());
  ASSERT_FALSE(strategy);
  EXPECT_NE(strategy.error().message.find("strategy \"stripes\""), std::string::npos) << strategy.error().message;
  auto none = read_scan_capture(dir / "nowhere");
  ASSERT_FALSE(none);
  EXPECT_NE(none.error().message.find("no capture index"), std::string::npos) << none.error().message;
}

// OpenCV's own patterns are ours, in the order opencv_gray_code_order names: the import
// relies on it.
TEST(OpenCvGrayCode, ItsPatternsAreOursInItsOrder) {
  const ImageSize projector{1920, 1080};
  auto opencv = cv::structured_light::GrayCodePattern::create(projector.width, projector.height);
  std::vector<cv::Mat> theirs;
  ASSERT_TRUE(opencv->generate(theirs));
  cv::Mat white, black;
  opencv->getImagesForShadowMasks(black, white);
  theirs.push_back(white);
  theirs.push_back(black);
  const std::vector<std::string> order = opencv_gray_code_order(projector);
  ASSERT_EQ(order.size(), theirs.size());
  std::map<std::string, cv::Mat> ours;
  for (const Pattern& p : gray_code_patterns(projector)) ours[p.name] = p.image;
  for (size_t k = 0; k < order.size(); ++k) EXPECT_EQ(cv::norm(ours.at(order[k]), theirs[k], cv::NORM_INF), 0) << k << " " << order[k];
}

// A capture laid out as OpenCV's samples write it decodes to the projector pixels OpenCV's
// GrayCodePattern reads from the same images, on the pixels both decode, to the bits ours
// reads (the finest stripes drown in the shell's blur, gray_code.h).
TEST(OpenCvGrayCode, TheImportDecodesAsOpenCvDoesOnTheSimImages) {
  const GrayCapture& g = gray_capture();
  testing::TempDir dir;
  const std::vector<std::string> order = opencv_gray_code_order(g.projector);
  std::filesystem::create_directories(dir / "cam0");
  std::vector<cv::Mat> images;
  for (size_t k = 0; k < order.size(); ++k) {
    images.push_back(g.capture.images.at(order[k])[0]);
    ASSERT_TRUE(cv::imwrite((dir / "cam0" / fmt::format("im{:02d}.png", k)).string(), images.back()));
  }
  auto imported = read_opencv_gray_code_capture(dir.path(), g.projector);
  ASSERT_TRUE(imported) << imported.error().message;
  EXPECT_EQ(imported->strategy, "gray");
  EXPECT_EQ(imported->cameras, std::vector<std::string>{"cam0"});
  std::map<std::string, cv::Mat> named;
  for (const auto& [name, per_camera] : imported->capture.images) named[name] = per_camera[0];
  const GrayCodeOptions options;
  auto ours = decode_gray_code(g.projector, named, options);
  ASSERT_TRUE(ours) << ours.error().message;

  // OpenCV's decoding with its own shadow mask (white - black over 40 DN, decode()'s
  // default). Its default white threshold refuses a pixel when any bit, the finest included,
  // differs from its inverse by under 5 DN; behind a scattering shell the finest stripes
  // always do, so it is set to 0 and every bit is read by its sign, as decode() reads it.
  auto opencv = cv::structured_light::GrayCodePattern::create(g.projector.width, g.projector.height);
  opencv->setWhiteThreshold(0);
  std::vector<cv::Mat> patterns(images.begin(), images.end() - 2);
  const cv::Mat& white = images[images.size() - 2];
  const cv::Mat& black = images.back();
  const int block = 1 << options.ignored_low_bits;
  int both = 0, agree = 0, lit = 0;
  for (int y = 0; y < white.rows; ++y) {
    for (int x = 0; x < white.cols; ++x) {
      const cv::Vec2i mine = ours->at<cv::Vec2i>(y, x);
      if (mine[0] < 0) continue;
      // OpenCV's decode() masks shadows by white - black over its black threshold (40).
      if (white.at<uint8_t>(y, x) - black.at<uint8_t>(y, x) <= 40) continue;
      ++lit;
      cv::Point point;
      if (opencv->getProjPixel(patterns, x, y, point)) continue;  // true: OpenCV could not decode it
      if (point.x >= g.projector.width || point.y >= g.projector.height) continue;
      ++both;
      agree += (point.x / block) * block == mine[0] && (point.y / block) * block == mine[1];
    }
  }
  EXPECT_GT(both, 20000) << "too few pixels decoded by both to compare (" << lit << " lit over 40 DN)";
  EXPECT_GE(static_cast<double>(agree) / both, 0.99) << agree << " of " << both;
}

TEST(OpenCvGrayCode, AFolderWithTheWrongImageCountSaysWhatItNeeds) {
  testing::TempDir dir;
  std::filesystem::create_directories(dir / "cam0");
  ASSERT_TRUE(cv::imwrite((dir / "cam0/00.png").string(), cv::Mat(4, 4, CV_8UC1, cv::Scalar(0))));
  auto r = read_opencv_gray_code_capture(dir.path(), {1920, 1080});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("1 images, but a 1920x1080 projector's Gray code has 46"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace touchshell::calib
