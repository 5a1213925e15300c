#include "touchshell/hw/backoff.h"

#include <gtest/gtest.h>

namespace touchshell::hw {
namespace {

TEST(ReconnectBackoff, DoublesFromTheFirstDelayUpToTheCeilingAndStartsOverAfterAReset) {
  ReconnectBackoff backoff({100'000'000, 2, 1'000'000'000});
  EXPECT_EQ(backoff.next_delay(), 100'000'000);
  EXPECT_EQ(backoff.next_delay(), 200'000'000);
  EXPECT_EQ(backoff.next_delay(), 400'000'000);
  EXPECT_EQ(backoff.next_delay(), 800'000'000);
  EXPECT_EQ(backoff.next_delay(), 1'000'000'000);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(backoff.next_delay(), 1'000'000'000) << "no overflow after many tries";
  backoff.reset();
  EXPECT_EQ(backoff.next_delay(), 100'000'000);
}

}  // namespace
}  // namespace touchshell::hw
