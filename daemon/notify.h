// The systemd service manager protocol (sd_notify): READY, STATUS, WATCHDOG, STOPPING, RELOADING.
// Outside systemd (no NOTIFY_SOCKET) every call is a cheap no-op. Called from the supervisor thread only.
#pragma once

#include <chrono>
#include <optional>
#include <string>

namespace drivable::daemon {

class ServiceNotifier {
 public:
  ServiceNotifier();

  [[nodiscard]] bool under_systemd() const noexcept { return enabled_; }
  // The watchdog interval systemd expects (WATCHDOG_USEC), if the watchdog is on for this process.
  [[nodiscard]] std::optional<std::chrono::microseconds> watchdog_interval() const noexcept { return watchdog_; }

  void ready(const std::string& status);
  void status(const std::string& line);
  void watchdog();
  void reloading();
  void reloaded();
  void stopping();

 private:
  void send(const std::string& message);
  bool enabled_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
};

}  // namespace drivable::daemon
