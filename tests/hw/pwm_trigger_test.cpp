// The PWM camera trigger against a folder laid out like /sys/class/pwm: what it writes, the
// export of a channel that is not there yet, and the errors that name the file.
#include "touchshell/hw/pwm_trigger.h"

#include <gtest/gtest.h>

#include <thread>

#include "test_support.h"

namespace touchshell::hw {
namespace {

using testing::read_file;
using testing::TempDir;
using testing::write_file;

// A chip with its export file, and channel `exported` already there (or none: -1).
std::filesystem::path fake_chip(const TempDir& dir, int exported) {
  const auto chip = dir / "pwmchip0";
  std::filesystem::create_directories(chip);
  write_file(chip / "export", "");
  if (exported >= 0) {
    const auto channel = chip / ("pwm" + std::to_string(exported));
    std::filesystem::create_directories(channel);
    for (const char* f : {"enable", "period", "duty_cycle"}) write_file(channel / f, "0");
  }
  return chip;
}

TEST(PwmSettings, APeriodOfTheRateAndAPulseThatFitsInIt) {
  auto s = pwm_settings(60, 100'000);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->period_ns, 16'666'667);
  EXPECT_EQ(s->duty_ns, 100'000);
  EXPECT_FALSE(pwm_settings(60, 17'000'000));
  EXPECT_FALSE(pwm_settings(60, 0));
  EXPECT_FALSE(pwm_settings(0, 100'000));
  EXPECT_EQ(pwm_chip_folder("pwmchip2"), "/sys/class/pwm/pwmchip2");
  EXPECT_EQ(pwm_chip_folder("/tmp/x/pwmchip0"), "/tmp/x/pwmchip0");
}

TEST(PwmTrigger, PulsesAtTheRateAndStopsWhenItGoes) {
  TempDir dir;
  const auto chip = fake_chip(dir, 2);
  {
    PwmTrigger trigger({"camera_trigger", chip, 2, std::chrono::milliseconds(100)});
    ASSERT_TRUE(trigger.start(60, 100'000));
    EXPECT_TRUE(trigger.running());
    EXPECT_EQ(read_file(chip / "pwm2" / "period"), "16666667");
    EXPECT_EQ(read_file(chip / "pwm2" / "duty_cycle"), "100000");
    EXPECT_EQ(read_file(chip / "pwm2" / "enable"), "1");
    EXPECT_EQ(read_file(chip / "export"), "") << "an exported channel is not exported again";
    // Another rate: the same channel, its new period.
    ASSERT_TRUE(trigger.start(30, 200'000));
    EXPECT_EQ(read_file(chip / "pwm2" / "period"), "33333333");
    EXPECT_EQ(read_file(chip / "pwm2" / "duty_cycle"), "200000");
  }
  EXPECT_EQ(read_file(chip / "pwm2" / "enable"), "0") << "the pulse stops with the trigger";
}

TEST(PwmTrigger, ExportsAChannelThatIsNotThereAndWaitsForIt) {
  TempDir dir;
  const auto chip = fake_chip(dir, -1);
  // The kernel makes the channel's folder once the export is written; udev then opens it up.
  std::thread kernel([&] {
    for (int i = 0; i < 200 && read_file(chip / "export").empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto channel = chip / ("pwm" + read_file(chip / "export"));
    std::filesystem::create_directories(channel);
    for (const char* f : {"enable", "period", "duty_cycle"}) write_file(channel / f, "0");
  });
  PwmTrigger trigger({"camera_trigger", chip, 1, std::chrono::milliseconds(2000)});
  const Status started = trigger.start(60, 100'000);
  kernel.join();
  ASSERT_TRUE(started) << started.error().message;
  EXPECT_EQ(read_file(chip / "export"), "1");
  EXPECT_EQ(read_file(chip / "pwm1" / "enable"), "1");
}

TEST(PwmTrigger, ErrorsNameTheChipTheChannelOrTheFile) {
  TempDir dir;
  PwmTrigger missing({"camera_trigger", dir / "pwmchip9", 0, std::chrono::milliseconds(50)});
  auto s = missing.start(60, 100'000);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("pwmchip9: no such PWM chip"), std::string::npos) << s.error().message;
  EXPECT_FALSE(missing.running());

  const auto chip = fake_chip(dir, -1);
  PwmTrigger never({"camera_trigger", chip, 3, std::chrono::milliseconds(50)});
  s = never.start(60, 100'000);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("pwm3 did not appear within 50 ms of exporting channel 3"), std::string::npos) << s.error().message;

  const auto broken = fake_chip(dir, 0);
  std::filesystem::remove(broken / "pwm0" / "period");
  PwmTrigger no_period({"camera_trigger", broken, 0, std::chrono::milliseconds(50)});
  s = no_period.start(60, 100'000);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("pwm0/period: cannot open: No such file or directory"), std::string::npos) << s.error().message;

  PwmTrigger too_wide({"camera_trigger", broken, 0, std::chrono::milliseconds(50)});
  s = too_wide.start(60, 20'000'000);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("does not fit in the 16666667 ns period of 60 Hz"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace touchshell::hw
