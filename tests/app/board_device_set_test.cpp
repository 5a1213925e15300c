// open_board_devices on a board with real devices and a PWM camera trigger, the chip a
// folder laid out like /sys/class/pwm: the pulse runs while the devices are open.
#include "touchshell/app/board_device_set.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.h"

namespace touchshell::app {
namespace {

using testing::read_file;
using testing::TempDir;
using testing::write_file;

TEST(OpenBoardDevices, PulsesTheBoardsPwmCameraTriggerAtTheTriggeredCamerasRateWhileOpen) {
  TempDir dir;
  const auto chip = dir / "pwmchip0";
  std::filesystem::create_directories(chip / "pwm1");
  write_file(chip / "export", "");
  for (const char* f : {"enable", "period", "duty_cycle"}) write_file(chip / "pwm1" / f, "0");
  nlohmann::json doc = {
      {"name", "triggered"},
      {"cameras", {{{"name", "left"}, {"backend", "v4l2"}, {"device", "/dev/video-left"}, {"resolution", {640, 400}}, {"fps", 50}, {"trigger", "external"}},
                   {{"name", "right"}, {"backend", "v4l2"}, {"device", "/dev/video-right"}, {"resolution", {640, 400}}, {"fps", 50}, {"trigger", "external"}}}},
      {"projectors", {{{"name", "proj0"}, {"backend", "offscreen"}, {"resolution", {1280, 720}}}}},
      {"camera_trigger", {{"backend", "pwm"}, {"chip", chip.string()}, {"channel", 1}, {"pulse_us", 200}}},
      {"storage", {{"directory", (dir / "state").string()}}}};
  write_file(dir / "board.json", doc.dump());
  auto board = load_board(dir / "board.json");
  ASSERT_TRUE(board) << board.error().message;
  SteppedClock clock;
  {
    auto opened = open_board_devices(*board, clock, {});
    ASSERT_TRUE(opened) << opened.error().message;
    CameraTrigger* trigger = opened->devices->camera_trigger();
    ASSERT_NE(trigger, nullptr);
    EXPECT_TRUE(trigger->running());
    EXPECT_EQ(read_file(chip / "pwm1" / "period"), "20000000");  // 50 Hz
    EXPECT_EQ(read_file(chip / "pwm1" / "duty_cycle"), "200000");
    EXPECT_EQ(read_file(chip / "pwm1" / "enable"), "1");
  }
  EXPECT_EQ(read_file(chip / "pwm1" / "enable"), "0") << "closing the devices stops the pulse";

  // A chip that is not there: the devices do not open, and the error names it.
  board->camera_trigger->chip = (dir / "pwmchip7").string();
  auto missing = open_board_devices(*board, clock, {});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("pwmchip7: no such PWM chip"), std::string::npos) << missing.error().message;
}

}  // namespace
}  // namespace touchshell::app
