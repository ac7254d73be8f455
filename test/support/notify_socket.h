// Plays systemd's side of the sd_notify protocol for tests: a unix datagram socket whose path goes into the
// child's NOTIFY_SOCKET, collecting the messages (READY=1, STATUS=..., WATCHDOG=1, STOPPING=1).
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace drivable::test {

class NotifySocket {
 public:
  NotifySocket();
  ~NotifySocket();
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;

  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  [[nodiscard]] std::string env() const { return "NOTIFY_SOCKET=" + path_; }

  // Waits until a received message contains `needle` (each datagram may hold several lines); true if seen.
  bool wait_for(const std::string& needle, std::chrono::milliseconds timeout);
  // Every datagram received so far.
  [[nodiscard]] const std::vector<std::string>& messages() const noexcept { return messages_; }
  // Reads what is pending without waiting.
  void drain();

 private:
  int fd_ = -1;
  std::string path_;
  std::vector<std::string> messages_;
};

}  // namespace drivable::test
