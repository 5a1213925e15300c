#include "touchshell/hw/retry.h"

#include <cerrno>
#include <thread>

namespace touchshell::hw {

int retry_interrupted(const std::function<int()>& call, const RetryOptions& options,
                      const std::function<void(std::chrono::microseconds)>& pause) {
  int interrupted = 0, again = 0;
  for (;;) {
    const int result = call();
    if (result != -1) return result;
    const int error = errno;
    if (error == EINTR && interrupted < options.max_interrupted) {
      ++interrupted;
      continue;
    }
    if (error == EAGAIN && again < options.max_again) {
      ++again;
      if (pause) {
        pause(options.again_pause);
      } else {
        std::this_thread::sleep_for(options.again_pause);
      }
      errno = error;
      continue;
    }
    errno = error;
    return result;
  }
}

}  // namespace touchshell::hw
