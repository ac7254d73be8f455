// Process signals as events for the supervisor loop: the signals are blocked in every thread (call
// block_process_signals() before any thread starts) and read synchronously through a signalfd, so no code runs
// in signal-handler context.
#pragma once

#include <chrono>

namespace drivable::daemon {

enum class SignalEvent { kNone, kStop, kReload, kReport };

// Blocks SIGTERM, SIGINT, SIGHUP, SIGUSR1 and SIGPIPE in the calling thread (threads started later inherit it).
void block_process_signals();

class SignalWaiter {
 public:
  SignalWaiter();   // throws std::system_error when signalfd cannot be created
  ~SignalWaiter();
  SignalWaiter(const SignalWaiter&) = delete;
  SignalWaiter& operator=(const SignalWaiter&) = delete;

  // Waits up to `timeout` for a signal; kNone on timeout.
  SignalEvent wait(std::chrono::milliseconds timeout);

 private:
  int fd_ = -1;
};

}  // namespace drivable::daemon
