// The real V4L2 device, through libv4l2: v4l2_open/v4l2_ioctl/v4l2_mmap behave as the system
// calls do, and add conversions for cameras with vendor formats.
#include <fcntl.h>
#include <libv4l2.h>
#include <poll.h>
#include <sys/mman.h>

#include <cerrno>

#include "touchshell/hw/v4l2_camera.h"

namespace touchshell::hw {
namespace {

class SystemV4l2Device final : public V4l2Device {
 public:
  ~SystemV4l2Device() override { close(); }
  int open(const std::string& path) override {
    close();
    // Non-blocking: next_frame() waits in poll(), with a timeout, never in DQBUF.
    fd_ = v4l2_open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    return fd_ < 0 ? -1 : 0;
  }
  void close() override {
    if (fd_ >= 0) v4l2_close(fd_);
    fd_ = -1;
  }
  int ioctl(unsigned long request, void* argument) override {
    if (fd_ < 0) {
      errno = EBADF;
      return -1;
    }
    return v4l2_ioctl(fd_, request, argument);
  }
  void* mmap(size_t length, int64_t offset) override {
    void* address = v4l2_mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, offset);
    return address == MAP_FAILED ? nullptr : address;
  }
  void munmap(void* address, size_t length) override { v4l2_munmap(address, length); }
  int wait_readable(int timeout_ms) override {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, timeout_ms);
    if (ready > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(p.revents & POLLIN)) {
      errno = ENODEV;  // the camera went away under the open descriptor
      return -1;
    }
    return ready;
  }

 private:
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<V4l2Device> make_system_v4l2_device() { return std::make_unique<SystemV4l2Device>(); }

}  // namespace touchshell::hw
