#pragma once
// Device calls that the kernel may interrupt. An ioctl that returns EINTR was interrupted by a
// signal before it did anything and is simply repeated; EAGAIN means "not now" (a
// non-blocking device with nothing ready, or a driver that is busy for a moment) and is
// repeated after a short pause, a bounded number of times, so that a wedged device becomes
// an error instead of a hang.

#include <chrono>
#include <functional>

namespace touchshell::hw {

struct RetryOptions {
  int max_interrupted = 100;  // EINTR: repeated at once, at most this often
  int max_again = 20;         // EAGAIN: repeated after `again_pause`, at most this often
  std::chrono::microseconds again_pause{500};
};

// Calls `call` until it returns something other than -1 with errno EINTR or EAGAIN, or the
// counts run out; returns its last result with errno as it left it. `pause` sleeps (a test
// passes its own). Pure apart from what `call` and `pause` do.
int retry_interrupted(const std::function<int()>& call, const RetryOptions& options = {},
                      const std::function<void(std::chrono::microseconds)>& pause = {});

}  // namespace touchshell::hw
