#include "pipeline/runtime/cpu_clock.h"

#include <fcntl.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include <charconv>

namespace drivable::pipeline::runtime {

int64_t thread_cpu_ns() noexcept {
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0) return 0;
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + static_cast<int64_t>(ts.tv_nsec);
}

int64_t thread_involuntary_switches() noexcept {
  rusage usage{};
  if (getrusage(RUSAGE_THREAD, &usage) != 0) return 0;
  return static_cast<int64_t>(usage.ru_nivcsw);
}

namespace {

// This thread's schedstat file, open for the thread's lifetime.
class SchedstatFile {
 public:
  SchedstatFile() noexcept : fd_(::open("/proc/thread-self/schedstat", O_RDONLY | O_CLOEXEC)) {}
  ~SchedstatFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  SchedstatFile(const SchedstatFile&) = delete;
  SchedstatFile& operator=(const SchedstatFile&) = delete;
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  int fd_;
};

}  // namespace

int64_t thread_run_delay_ns() noexcept {
  thread_local const SchedstatFile file;
  if (file.fd() < 0) return 0;
  // "<ns on a CPU> <ns waiting in a run queue> <timeslices>\n" (Documentation/scheduler/sched-stats.rst).
  char text[96];
  const ssize_t n = ::pread(file.fd(), text, sizeof(text), 0);
  if (n <= 0) return 0;
  const char* end = text + n;
  const char* p = text;
  while (p < end && *p != ' ') ++p;
  int64_t delay = 0;
  if (p == end || std::from_chars(p + 1, end, delay).ec != std::errc{}) return 0;
  return delay;
}

}  // namespace drivable::pipeline::runtime
