#include "touchshell/app/notify.h"

#include <systemd/sd-daemon.h>

#include <algorithm>
#include <cstdlib>

#include <fmt/format.h>

#include "touchshell/core/log.h"

namespace touchshell::app {

std::chrono::microseconds watchdog_ping_interval(uint64_t watchdog_usec) {
  return std::chrono::microseconds(std::max<uint64_t>(1000, watchdog_usec / 2));
}

SystemdNotifier SystemdNotifier::from_environment() {
  SystemdNotifier n;
  const char* socket = std::getenv("NOTIFY_SOCKET");
  n.enabled_ = socket != nullptr && *socket != '\0';
  uint64_t usec = 0;
  // > 0: the watchdog is on for this process (sd_watchdog_enabled checks WATCHDOG_PID too).
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    n.watchdog_usec_ = usec;
    n.ping_interval_ = watchdog_ping_interval(usec);
  }
  return n;
}

void SystemdNotifier::send(const std::string& message) {
  if (!enabled_) return;
  const int r = sd_notify(0, message.c_str());
  if (r < 0) log::category("daemon").warn("sd_notify({}) failed: error {}", message, -r);
}

void SystemdNotifier::ready(const std::string& status) {
  send("READY=1\nSTATUS=" + status);
  ready_ = true;
}
void SystemdNotifier::status(const std::string& status) { send("STATUS=" + status); }
void SystemdNotifier::watchdog() { send("WATCHDOG=1"); }
void SystemdNotifier::stopping() { send("STOPPING=1\nSTATUS=stopping"); }
bool SystemdNotifier::stretch_watchdog(std::chrono::seconds up_to) {
  if (!ping_interval_ || !ready_) return false;
  send(fmt::format("WATCHDOG=1\nWATCHDOG_USEC={}", std::chrono::duration_cast<std::chrono::microseconds>(up_to).count()));
  return true;
}
void SystemdNotifier::restore_watchdog() { send(fmt::format("WATCHDOG_USEC={}\nWATCHDOG=1", watchdog_usec_)); }

}  // namespace touchshell::app
