#include "daemon/signals.h"

#include <poll.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <system_error>

namespace drivable::daemon {
namespace {

sigset_t handled_signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGHUP);
  sigaddset(&set, SIGUSR1);
  sigaddset(&set, SIGPIPE);
  return set;
}

}  // namespace

void block_process_signals() {
  sigset_t set = handled_signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
}

SignalWaiter::SignalWaiter() {
  sigset_t set = handled_signals();
  fd_ = signalfd(-1, &set, SFD_CLOEXEC | SFD_NONBLOCK);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "signalfd");
}

SignalWaiter::~SignalWaiter() {
  if (fd_ >= 0) close(fd_);
}

SignalEvent SignalWaiter::wait(std::chrono::milliseconds timeout) {
  pollfd p{fd_, POLLIN, 0};
  const int n = poll(&p, 1, static_cast<int>(timeout.count()));
  if (n <= 0) return SignalEvent::kNone;
  signalfd_siginfo info{};
  if (read(fd_, &info, sizeof info) != static_cast<ssize_t>(sizeof info)) return SignalEvent::kNone;
  switch (info.ssi_signo) {
    case SIGTERM:
    case SIGINT:
      return SignalEvent::kStop;
    case SIGHUP:
      return SignalEvent::kReload;
    case SIGUSR1:
      return SignalEvent::kReport;
    default:
      return SignalEvent::kNone;  // SIGPIPE: ignored, the socket write reports EPIPE
  }
}

}  // namespace drivable::daemon
