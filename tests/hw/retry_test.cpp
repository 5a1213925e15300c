#include "touchshell/hw/retry.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <vector>

namespace touchshell::hw {
namespace {

// A call that fails with the given errnos in turn, then returns 7.
struct ScriptedCall {
  std::vector<int> errors;
  size_t calls = 0;
  int operator()() {
    if (calls < errors.size()) {
      errno = errors[calls++];
      return -1;
    }
    ++calls;
    return 7;
  }
};

TEST(RetryInterrupted, RepeatsInterruptedCallsAtOnceAndBusyOnesAfterAPause) {
  ScriptedCall call{{EINTR, EINTR, EAGAIN, EINTR, EAGAIN}};
  std::vector<std::chrono::microseconds> pauses;
  const int result = retry_interrupted([&] { return call(); }, {}, [&](std::chrono::microseconds p) { pauses.push_back(p); });
  EXPECT_EQ(result, 7);
  EXPECT_EQ(call.calls, 6u);
  EXPECT_EQ(pauses.size(), 2u) << "a pause for each EAGAIN, none for EINTR";
}

TEST(RetryInterrupted, GivesOtherErrorsBackAtOnceWithTheirErrno) {
  ScriptedCall call{{ENODEV}};
  EXPECT_EQ(retry_interrupted([&] { return call(); }), -1);
  EXPECT_EQ(errno, ENODEV);
  EXPECT_EQ(call.calls, 1u);
}

TEST(RetryInterrupted, ADeviceThatStaysBusyBecomesAnErrorInsteadOfAHang) {
  ScriptedCall call{std::vector<int>(1000, EAGAIN)};
  RetryOptions options;
  options.max_again = 5;
  EXPECT_EQ(retry_interrupted([&] { return call(); }, options, [](std::chrono::microseconds) {}), -1);
  EXPECT_EQ(errno, EAGAIN);
  EXPECT_EQ(call.calls, 6u);
}

}  // namespace
}  // namespace touchshell::hw
