// The thread clocks: CPU time is the calling thread's own (a sleep adds almost none, another thread's work adds
// none), and two threads made to share one core preempt each other. Bounds are loose on purpose: the machine is
// shared, and these check what is read, not how fast anything runs.
#include "pipeline/runtime/cpu_clock.h"

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "pipeline/runtime/doorbell.h"
#include "test/support/first_allowed_core.h"

namespace drivable::pipeline::runtime {
namespace {

// Spins until `wall_ns` of wall time have passed; returns what the thread's clocks saw meanwhile.
ThreadUsage spin_for(int64_t wall_ns) {
  const ThreadUsage before = ThreadUsage::now();
  const int64_t until = monotonic_ns() + wall_ns;
  volatile uint64_t sink = 0;
  while (monotonic_ns() < until) {
    for (int k = 0; k < 1000; ++k) sink = sink + static_cast<uint64_t>(k);
  }
  return ThreadUsage::now() - before;
}

TEST(CpuClock, CpuTimeAdvancesWhileSpinningAndNeverOutrunsTheWallClock) {
  const int64_t w0 = monotonic_ns();
  const ThreadUsage used = spin_for(20'000'000);
  const int64_t wall = monotonic_ns() - w0;
  EXPECT_GT(used.cpu_ns, 0);
  // One thread cannot run longer than the time that passed (1 ms: the clocks' granularity and read order).
  EXPECT_LE(used.cpu_ns, wall + 1'000'000);
  EXPECT_GE(used.involuntary_switches, 0);
}

TEST(CpuClock, ASleepCostsAlmostNoCpuTime) {
  const ThreadUsage before = ThreadUsage::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const ThreadUsage used = ThreadUsage::now() - before;
  EXPECT_LT(used.cpu_ns, 5'000'000);  // 10 % of the sleep: the wake-up costs microseconds
}

TEST(CpuClock, RunDelayNeverGoesBack) {
  const int64_t a = thread_run_delay_ns();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // a wake-up: may wait for a CPU, never less than 0
  const int64_t b = thread_run_delay_ns();
  EXPECT_GE(a, 0);
  EXPECT_GE(b, a);
}

TEST(CpuClock, AnotherThreadsWorkIsNotCounted) {
  std::atomic<int64_t> worker_cpu{0};
  const ThreadUsage before = ThreadUsage::now();
  std::thread worker([&] { worker_cpu = spin_for(40'000'000).cpu_ns; });
  worker.join();  // sleeps in the join while the worker spins
  const ThreadUsage used = ThreadUsage::now() - before;
  EXPECT_GT(worker_cpu.load(), 0);
  EXPECT_LT(used.cpu_ns, worker_cpu.load());
  EXPECT_LT(used.cpu_ns, 5'000'000);
}

// Two spinning threads pinned to the same core: the scheduler has to take turns between them (its slices are a
// few ms), so each is switched out involuntarily within 150 ms.
TEST(CpuClock, TwoSpinnersOnOneCorePreemptEachOther) {
  const int core = test::first_allowed_core();
  ASSERT_GE(core, 0);
  std::atomic<int> pinned{0};
  std::atomic<bool> go{false};
  int64_t switches[2] = {-1, -1}, delays[2] = {-1, -1};
  bool pin_ok[2] = {false, false};
  auto body = [&](int i) {
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(core, &one);
    pin_ok[i] = pthread_setaffinity_np(pthread_self(), sizeof(one), &one) == 0;
    pinned.fetch_add(1);
    while (!go.load()) std::this_thread::yield();
    const int64_t delay = thread_run_delay_ns();
    switches[i] = spin_for(150'000'000).involuntary_switches;
    delays[i] = thread_run_delay_ns() - delay;
  };
  std::thread a(body, 0), b(body, 1);
  while (pinned.load() < 2) std::this_thread::yield();
  go = true;
  a.join();
  b.join();
  ASSERT_TRUE(pin_ok[0] && pin_ok[1]) << "could not pin the threads";
  EXPECT_GT(switches[0], 0);
  EXPECT_GT(switches[1], 0);
  // Taking turns, each stood in the run queue while the other ran (unless the kernel has no schedstat: 0).
  if (thread_run_delay_ns() > 0) {
    EXPECT_GT(delays[0], 0);
    EXPECT_GT(delays[1], 0);
  }
}

}  // namespace
}  // namespace drivable::pipeline::runtime
