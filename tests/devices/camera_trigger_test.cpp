// trigger_period(): the one rule by which the sysfs PWM and the sim trigger accept a rate and
// a pulse.
#include <gtest/gtest.h>

#include <limits>

#include "touchshell/devices/camera_trigger.h"

namespace touchshell {
namespace {

TEST(TriggerPeriod, IsTheFramePeriodWhenThePulseFitsInIt) {
  auto p = trigger_period(60, 100'000);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(*p, 16'666'667);
  auto almost_all = trigger_period(100, 9'999'999);
  ASSERT_TRUE(almost_all) << almost_all.error().message;
  EXPECT_EQ(*almost_all, 10'000'000);
}

TEST(TriggerPeriod, RefusesAPulseThatDoesNotFitAndARateThatCannotBePulsed) {
  for (const Nanoseconds pulse : {Nanoseconds{0}, Nanoseconds{-5}, Nanoseconds{16'666'667}, Nanoseconds{20'000'000}}) {
    auto p = trigger_period(60, pulse);
    ASSERT_FALSE(p) << pulse;
    EXPECT_NE(p.error().message.find("does not fit in the 16666667 ns period of 60 Hz"), std::string::npos) << p.error().message;
  }
  for (const double hz : {0.0, -60.0, std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    auto p = trigger_period(hz, 100'000);
    ASSERT_FALSE(p) << hz;
    EXPECT_NE(p.error().message.find("cannot be pulsed"), std::string::npos) << p.error().message;
  }
}

}  // namespace
}  // namespace touchshell
