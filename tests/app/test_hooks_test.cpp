#include "touchshell/app/test_hooks.h"

#include <gtest/gtest.h>
#include <stdlib.h>

namespace touchshell::app {
namespace {

// The hooks unplug cameras and hang the main loop: a real box must not obey one left in its
// unit's environment.
TEST(SimTestHook, ActsOnASimBoardOnly) {
  ASSERT_EQ(setenv("TOUCHSHELL_TEST_HOOK_UNDER_TEST", "cam2:8:20", 1), 0);
  EXPECT_EQ(sim_test_hook("TOUCHSHELL_TEST_HOOK_UNDER_TEST", true), std::optional<std::string>("cam2:8:20"));
  EXPECT_EQ(sim_test_hook("TOUCHSHELL_TEST_HOOK_UNDER_TEST", false), std::nullopt);
  ASSERT_EQ(unsetenv("TOUCHSHELL_TEST_HOOK_UNDER_TEST"), 0);
  EXPECT_EQ(sim_test_hook("TOUCHSHELL_TEST_HOOK_UNDER_TEST", true), std::nullopt);
}

}  // namespace
}  // namespace touchshell::app
