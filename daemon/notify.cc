#include "daemon/notify.h"

#include <systemd/sd-daemon.h>

#include <cstdlib>

namespace drivable::daemon {

ServiceNotifier::ServiceNotifier() {
  const char* socket = std::getenv("NOTIFY_SOCKET");
  enabled_ = socket != nullptr && *socket != '\0';
  uint64_t usec = 0;
  // unset_environment = 0: child processes we never start would not care, and tests read it back.
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
}

void ServiceNotifier::send(const std::string& message) {
  if (enabled_) sd_notify(0, message.c_str());
}

void ServiceNotifier::ready(const std::string& status_line) { send("READY=1\nSTATUS=" + status_line); }
void ServiceNotifier::status(const std::string& line) { send("STATUS=" + line); }
void ServiceNotifier::watchdog() { send("WATCHDOG=1"); }
void ServiceNotifier::reloading() { send("RELOADING=1"); }
void ServiceNotifier::reloaded() { send("READY=1"); }
void ServiceNotifier::stopping() { send("STOPPING=1"); }

}  // namespace drivable::daemon
