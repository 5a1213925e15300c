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
  ReplayCamera camera({"cam0", folder, {6, 4}, 100, true, nullptr}, clock);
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

TEST(ReplayCamera, TheCamerasOfARecordingKeepTheTimesBetweenThemHoweverLateEachStarts) {
  const testing::TempDir dir;
  // Camera 1 captured 3 ms after camera 0, as free-running cameras do.
  for (const auto& [name, first] : {std::pair{"cam0", Nanoseconds{7'000'000'000}}, {"cam1", Nanoseconds{7'003'000'000}}}) {
    auto recorder = FrameRecorder::create(dir / name);
    ASSERT_TRUE(recorder) << recorder.error().message;
    for (uint64_t k = 0; k < 3; ++k) {
      ASSERT_TRUE(recorder->write({k, first + static_cast<Nanoseconds>(k) * 16'666'667, cv::Mat(4, 6, CV_8UC1, cv::Scalar(1))}));
    }
  }
  SteppedClock clock(1'000);
  auto timeline = std::make_shared<ReplayTimeline>();
  ReplayCamera first({"cam0", dir / "cam0", {6, 4}, 60, true, timeline}, clock);
  ReplayCamera second({"cam1", dir / "cam1", {6, 4}, 60, true, timeline}, clock);
  ASSERT_TRUE(first.start());
  clock.advance(40'000'000);  // the second starts 40 ms later (reading its recording, say)
  ASSERT_TRUE(second.start());
  auto a = first.next_frame();
  auto b = second.next_frame();
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->timestamp, 1'000);
  EXPECT_EQ(b->timestamp - a->timestamp, 3'000'000);  // as recorded, not 40 ms
  // With all of them stopped, the next start fixes the timeline anew.
  first.stop();
  second.stop();
  clock.advance(1'000'000'000);
  ASSERT_TRUE(second.start());
  auto again = second.next_frame();
  ASSERT_TRUE(again);
  EXPECT_EQ(again->timestamp, clock.now());
}

TEST(ReplayCamera, ARecordingOfAnotherSizeOrAMissingOneFailsAtStart) {
  const testing::TempDir dir;
  const auto folder = dir / "cam0";
  auto recorder = FrameRecorder::create(folder);
  ASSERT_TRUE(recorder);
  ASSERT_TRUE(recorder->write({0, 1, cv::Mat(4, 6, CV_8UC1, cv::Scalar(9))}));
  SteppedClock clock;
  ReplayCamera wrong({"cam0", folder, {640, 480}, 60, true, nullptr}, clock);
  const Status s = wrong.start();
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("the recording is 6x4, the board says 640x480"), std::string::npos) << s.error().message;
  ReplayCamera missing({"cam3", folder / "nothing", {6, 4}, 60, true, nullptr}, clock);
  const Status m = missing.start();
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("cam3"), std::string::npos);
  EXPECT_NE(m.error().message.find("frames.csv: cannot read"), std::string::npos) << m.error().message;
}

}  // namespace
}  // namespace touchshell::hw
