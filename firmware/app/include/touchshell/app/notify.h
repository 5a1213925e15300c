#pragma once
// Telling systemd how the daemon is doing (Type=notify): READY=1 once the devices are open,
// WATCHDOG=1 from the main loop at half the unit's WatchdogSec (so a hung loop is killed and
// restarted), STOPPING=1 on the way out, and STATUS= lines for `systemctl status`. Outside
// systemd (no NOTIFY_SOCKET) every call does nothing.

#include <chrono>
#include <cstdint>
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
  // A ping, and the watchdog's timeout set to `up_to` (sd_notify's WATCHDOG_USEC=). False,
  // sending nothing, without a watchdog or before READY (systemd's start timeout applies
  // then, not the watchdog).
  bool stretch_watchdog(std::chrono::seconds up_to);
  // Back to the unit's WatchdogSec, with a ping.
  void restore_watchdog();

 private:
  void send(const std::string& message);
  bool enabled_ = false;
  bool ready_ = false;
  uint64_t watchdog_usec_ = 0;
  std::optional<std::chrono::microseconds> ping_interval_;
};

// For a step the main loop knows to be long and cannot ping through: the devices reopened, a
// lookup table loaded, the head fitted and training started take seconds on a small board,
// near the unit's 10 s WatchdogSec. While this lives systemd waits up to `up_to`; a step that
// hangs past that is still killed and restarted.
class WatchdogStretch {
 public:
  WatchdogStretch(SystemdNotifier& notifier, std::chrono::seconds up_to) : notifier_(notifier), stretched_(notifier.stretch_watchdog(up_to)) {}
  ~WatchdogStretch() {
    if (stretched_) notifier_.restore_watchdog();
  }
  WatchdogStretch(const WatchdogStretch&) = delete;
  WatchdogStretch& operator=(const WatchdogStretch&) = delete;

 private:
  SystemdNotifier& notifier_;
  bool stretched_;
};

// Half of a watchdog timeout in microseconds, at least 1 ms. Pure.
std::chrono::microseconds watchdog_ping_interval(uint64_t watchdog_usec);

}  // namespace touchshell::app
