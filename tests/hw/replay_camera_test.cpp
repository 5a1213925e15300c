#include "touchshell/hw/replay_camera.h"

#include <gtest/gtest.h>

#include <fstream>

#include "test_support.h"

namespace touchshell::hw {
namespace {

TEST(ParseFrameIndex, ReadsFramesAndNamesTheLineOfEveryMistake) {
  auto ok = parse_frame_index("sequence,timestamp_ns,file\n0,100,a.png\n2,300,b.png\n", "/rec/cam0");
  ASSERT_TRUE(ok) << ok.error().message;
  ASSERT_EQ(ok->size(), 2u);
  EXPECT_EQ((*ok)[1].sequence, 2u);
  EXPECT_EQ((*ok)[1].timestamp, 300);
  EXPECT_EQ((*ok)[1].file, "/rec/cam0/b.png");
  const std::pair<const char*, const char*> bad[] = {
      {"seq,ts,file\n0,1,a.png\n", "frames.csv:1: expected the header"},
      {"sequence,timestamp_ns,file\n0,1\n", "frames.csv:2: expected"},
      {"sequence,timestamp_ns,file\nx,1,a.png\n", "frames.csv:2: the sequence"},
      {"sequence,timestamp_ns,file\n0,1.5,a.png\n", "frames.csv:2: the timestamp"},
      {"sequence,timestamp_ns,file\n0,1,../../etc/passwd\n", "frames.csv:2: the file must be"},
      {"sequence,timestamp_ns,file\n0,1,/etc/passwd\n", "frames.csv:2: the file must be"},
      {"sequence,timestamp_ns,file\n0,5,a.png\n1,5,b.png\n", "frames.csv:3: sequences and timestamps must increase"},
      {"sequence,timestamp_ns,file\n", "no frames"},
  };
  for (const auto& [text, expected] : bad) {
    auto r = parse_frame_index(text, "/rec/cam0");
    ASSERT_FALSE(r) << text;
    EXPECT_NE(r.error().message.find(expected), std::string::npos) << r.error().message;
  }
}

TEST(ReplayCamera, PlaysARecordingAtItsPaceWithItsGapsAndLoopsWithTimeGoingOn) {
  const testing::TempDir dir;
  const auto folder = dir / "cam0";
  auto recorder = FrameRecorder::create(folder);
  ASSERT_TRUE(recorder) << recorder.error().message;
  // Three frames 10 ms apart, the third one after a dropped frame.
  const std::pair<uint64_t, Nanoseconds> recorded[] = {{40, 5'000'000'000}, {41, 5'010'000'000}, {43, 5'030'000'000}};
  for (const auto& [sequence, t] : recorded) {
    Frame f{sequence, t, cv::Mat(4, 6, CV_8UC1, cv::Scalar(static_cast<double>(sequence)))};
    ASSERT_TRUE(recorder->write(f));
  }
  EXPECT_FALSE(FrameRecorder::create(folder)) << "never into a folder that has a recording";
  SteppedClock clock(100);
  ReplayCamera camera({"cam0", folder, {6, 4}, 100, true}, clock);
  ASSERT_TRUE(camera.start());
  const uint64_t expected_sequence[] = {0, 1, 3, 4, 5, 7};
  const Nanoseconds expected_time[] = {100, 10'000'100, 30'000'100, 40'000'100, 50'000'100, 70'000'100};
  const int expected_value[] = {40, 41, 43, 40, 41, 43};
  for (int i = 0; i < 6; ++i) {
    auto f = camera.next_frame();
    ASSERT_TRUE(f) << f.error().message;
    EXPECT_EQ(f->sequence, expected_sequence[i]) << i;
    EXPECT_EQ(f->timestamp, expected_time[i]) << i;
    EXPECT_EQ(clock.now(), expected_time[i]) << "it waits for each frame's time";
    EXPECT_EQ(f->image.at<uint8_t>(0, 0), expected_value[i]);
  }
}

TEST(ReplayCamera, ARecordingOfAnotherSizeOrAMissingOneFailsAtStart) {
  const testing::TempDir dir;
  const auto folder = dir / "cam0";
  auto recorder = FrameRecorder::create(folder);
  ASSERT_TRUE(recorder);
  ASSERT_TRUE(recorder->write({0, 1, cv::Mat(4, 6, CV_8UC1, cv::Scalar(9))}));
  SteppedClock clock;
  ReplayCamera wrong({"cam0", folder, {640, 480}, 60, true}, clock);
  const Status s = wrong.start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("the recording is 6x4, the board says 640x480"), std::string::npos) << s.error().message;
  ReplayCamera missing({"cam3", folder / "nothing", {6, 4}, 60, true}, clock);
  const Status m = missing.start();
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("cam3"), std::string::npos);
  EXPECT_NE(m.error().message.find("frames.csv: cannot read"), std::string::npos) << m.error().message;
}

}  // namespace
}  // namespace touchshell::hw
