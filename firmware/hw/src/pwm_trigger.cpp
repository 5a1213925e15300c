#include "touchshell/hw/pwm_trigger.h"

#include <fcntl.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>

#include "touchshell/core/log.h"
#include "touchshell/devices/clock.h"

namespace touchshell::hw {
namespace {

spdlog::logger& logger() {
  static spdlog::logger& l = log::category("pwm");
  return l;
}

// Opening for writing fails first where it fails: a read-only /sys (the unit's
// ProtectKernelTunables=) or the permissions udev gave the files.
std::string open_failure_hint(int error) {
  if (error == EROFS) return " (the service's unit keeps /sys read-only: add the chip's folder, readlink -f of it, to ReadWritePaths=; board/README.md)";
  if (error == EACCES) return " (the service's user may not write the chip's files: a udev rule for the pwm subsystem; board/README.md)";
  return "";
}

}  // namespace

std::filesystem::path pwm_chip_folder(const std::string& chip) {
  if (chip.find('/') == std::string::npos) return std::filesystem::path("/sys/class/pwm") / chip;
  return chip;
}

Result<PwmSettings> pwm_settings(double hz, Nanoseconds pulse) {
  auto period = trigger_period(hz, pulse);
  if (!period) return make_error(period.error().message);
  return PwmSettings{*period, pulse};
}

std::filesystem::path PwmTrigger::channel_folder() const { return options_.chip / fmt::format("pwm{}", options_.channel); }

Status PwmTrigger::write(const std::filesystem::path& file, const std::string& value) const {
  // sysfs reports a refused value as the write's error, which a stream would hide.
  const int fd = ::open(file.c_str(), O_WRONLY | O_TRUNC | O_CLOEXEC);
  if (fd < 0) {
    const int error = errno;
    return make_error(fmt::format("camera trigger {}: {}: cannot open: {}{}", options_.name, file.string(), std::strerror(error), open_failure_hint(error)));
  }
  const ssize_t n = ::write(fd, value.data(), value.size());
  const int error = errno;
  ::close(fd);
  if (n != static_cast<ssize_t>(value.size())) {
    return make_error(fmt::format("camera trigger {}: {}: cannot write '{}': {}", options_.name, file.string(), value,
                                  n < 0 ? std::strerror(error) : "a short write"));
  }
  return {};
}

Status PwmTrigger::start(double hz, Nanoseconds pulse) {
  auto settings = pwm_settings(hz, pulse);
  if (!settings) return make_error(fmt::format("camera trigger {}: {}", options_.name, settings.error().message));
  std::error_code ec;
  if (!std::filesystem::is_directory(options_.chip, ec)) {
    return make_error(fmt::format("camera trigger {}: {}: no such PWM chip (is the PWM overlay loaded? board/README.md, camera_trigger)",
                                  options_.name, options_.chip.string()));
  }
  const auto channel = channel_folder();
  if (!std::filesystem::is_directory(channel, ec)) {
    if (auto s = write(options_.chip / "export", std::to_string(options_.channel)); !s) return s;
    const auto deadline = std::chrono::steady_clock::now() + options_.export_wait;
    while (!std::filesystem::is_directory(channel, ec)) {
      if (std::chrono::steady_clock::now() >= deadline) {
        return make_error(fmt::format("camera trigger {}: {} did not appear within {} ms of exporting channel {}", options_.name, channel.string(),
                                      options_.export_wait.count(), options_.channel));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  // The duty cycle may never exceed the period, whatever the channel held before: it goes
  // to 0 first, then the period, then the pulse.
  for (const auto& [file, value] : {std::pair{"enable", std::string("0")}, std::pair{"duty_cycle", std::string("0")},
                                    std::pair{"period", std::to_string(settings->period_ns)},
                                    std::pair{"duty_cycle", std::to_string(settings->duty_ns)}, std::pair{"enable", std::string("1")}}) {
    if (auto s = write(channel / file, value); !s) return s;
  }
  running_ = true;
  logger().info("camera trigger {}: {} pulsing at {} Hz, {} ns wide", options_.name, channel.string(), hz, settings->duty_ns);
  return {};
}

void PwmTrigger::stop() {
  if (!running_) return;
  running_ = false;
  if (auto s = write(channel_folder() / "enable", "0"); !s) logger().warn("{}", s.error().message);
}

}  // namespace touchshell::hw
