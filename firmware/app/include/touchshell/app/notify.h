#pragma once
// Telling systemd how the daemon is doing (Type=notify): READY=1 once the devices are open,
// WATCHDOG=1 from the main loop at half the unit's WatchdogSec (so a hung loop is killed and
// restarted), STOPPING=1 on the way out, and STATUS= lines for `systemctl status`. Outside
// systemd (no NOTIFY_SOCKET) every call does nothing.

#include <chrono>
#include <optional>
#include <string>

namespace touchshell::app {

class SystemdNotifier {
 public:
  // Reads NOTIFY_SOCKET and WATCHDOG_USEC (and WATCHDOG_PID) from the environment, through
  // libsystemd.
  static SystemdNotifier from_environment();

  bool enabled() const { return enabled_; }
  // The interval to ping at: half the watchdog's timeout. Empty without a watchdog.
  std::optional<std::chrono::microseconds> ping_interval() const { return ping_interval_; }

  void ready(const std::string& status);
  void status(const std::string& status);
  void watchdog();
  void stopping();

 private:
  void send(const std::string& message);
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> ping_interval_;
};

// Half of a watchdog timeout in microseconds, at least 1 ms. Pure.
std::chrono::microseconds watchdog_ping_interval(uint64_t watchdog_usec);

}  // namespace touchshell::app
