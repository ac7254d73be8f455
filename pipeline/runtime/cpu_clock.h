// What the calling thread itself has used: its CPU time (CLOCK_THREAD_CPUTIME_ID) and the number of times the
// scheduler switched it out against its will (getrusage(RUSAGE_THREAD).ru_nivcsw). Beside a wall-clock duration,
// these tell the cost of a piece of work from the time the thread spent preempted by others (docs/runtime.md,
// "CPU time and preemption").
//
// Hot path: each reading is one syscall (none of these clocks has a vDSO fast path), no allocation, no lock. A failed
// call (not expected on Linux) reads as 0, so a difference of two readings is then 0 rather than garbage.
#pragma once

#include <cstdint>

namespace drivable::pipeline::runtime {

// CPU time the calling thread has run, user + system, in ns since the thread started.
[[nodiscard]] int64_t thread_cpu_ns() noexcept;

// Involuntary context switches of the calling thread since it started (a waiting thread that sleeps on a futex
// switches voluntarily and does not count).
[[nodiscard]] int64_t thread_involuntary_switches() noexcept;

// Time the calling thread has spent runnable but not running (waiting in a run queue: preempted, or woken and not
// yet given a CPU), in ns since it started: field 2 of /proc/thread-self/schedstat. The thread's first call opens
// the file and registers its closing at thread exit (the C runtime allocates once for that: start-up, per
// thread); later calls are one pread. 0 when the kernel has no schedstat.
[[nodiscard]] int64_t thread_run_delay_ns() noexcept;

// Both readings at one point of the calling thread; differences of two marks bracket a piece of work.
struct ThreadUsage {
  int64_t cpu_ns = 0;
  int64_t involuntary_switches = 0;

  [[nodiscard]] static ThreadUsage now() noexcept {
    return ThreadUsage{thread_cpu_ns(), thread_involuntary_switches()};
  }
  friend ThreadUsage operator-(const ThreadUsage& a, const ThreadUsage& b) noexcept {
    return ThreadUsage{a.cpu_ns - b.cpu_ns, a.involuntary_switches - b.involuntary_switches};
  }
};

}  // namespace drivable::pipeline::runtime
