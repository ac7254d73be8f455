// LaneRunner::run_measured: each stage's CPU time and preemption are read on the thread that ran it (reachable on
// the lane), and the run's switch count includes the lane's. Stages here spin or sleep for set wall times; the
// bounds are loose (a shared machine) and say which thread's clock was read, not how fast anything is.
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/runtime/cpu_clock.h"
#include "pipeline/runtime/doorbell.h"
#include "pipeline/runtime/stage_lanes.h"
#include "test/support/first_allowed_core.h"

namespace drivable::pipeline::runtime {
namespace {

enum class Work { kNothing, kSpin, kSleep };

class TimedStage final : public Stage {
 public:
  TimedStage(std::string name, Work work, int64_t ns) : name_(std::move(name)), work_(work), ns_(ns) {}
  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  void process(Frame& frame) noexcept override {
    (void)frame;
    ran_on_ = std::this_thread::get_id();
    if (work_ == Work::kSleep) std::this_thread::sleep_for(std::chrono::nanoseconds(ns_));
    if (work_ != Work::kSpin) return;
    const int64_t until = monotonic_ns() + ns_;
    volatile uint64_t sink = 0;
    while (monotonic_ns() < until) {
      for (int k = 0; k < 1000; ++k) sink = sink + static_cast<uint64_t>(k);
    }
  }
  [[nodiscard]] std::thread::id ran_on() const noexcept { return ran_on_; }

 private:
  std::string name_;
  Work work_;
  int64_t ns_;
  std::thread::id ran_on_;
};

struct Chain {
  StageList stages;
  std::vector<TimedStage*> by_index;
  void add(const char* name, Work work, int64_t ns) {
    auto s = std::make_unique<TimedStage>(name, work, ns);
    by_index.push_back(s.get());
    stages.push_back(std::move(s));
  }
};

TEST(LaneRunnerUsage, EachStageIsMeasuredOnTheThreadThatRanIt) {
  Chain c;
  c.add("ground", Work::kSpin, 5'000'000);
  c.add("road", Work::kSleep, 20'000'000);     // the perception thread sleeps...
  c.add("reachable", Work::kSpin, 15'000'000);  // ...while the lane spins
  c.add("fusion", Work::kNothing, 0);
  Lane lane;
  LaneRunner runner(c.stages, &lane, {});
  ASSERT_TRUE(runner.forks());
  Frame frame;
  std::vector<StageSample> samples(4, StageSample{-1, -1, -1});
  const ChainSample whole = runner.run_measured(frame, samples);
  EXPECT_EQ(c.by_index[2]->ran_on(), lane.thread().get_id());
  EXPECT_EQ(c.by_index[1]->ran_on(), std::this_thread::get_id());

  for (const auto& s : samples) {
    EXPECT_GE(s.wall_ns, 0);
    EXPECT_GE(s.cpu_ns, 0);
    EXPECT_GE(s.involuntary_switches, 0);
    EXPECT_LE(s.cpu_ns, s.wall_ns + 1'000'000);  // a thread cannot run longer than the time that passed
  }
  EXPECT_GT(samples[0].cpu_ns, 0);
  EXPECT_GE(samples[1].wall_ns, 20'000'000);
  // Road's thread slept: the lane's 15 ms of spinning beside it must not show in road's CPU time.
  EXPECT_LT(samples[1].cpu_ns, 5'000'000);
  EXPECT_GT(samples[2].cpu_ns, 0);
  EXPECT_GE(samples[2].wall_ns, 15'000'000);
  EXPECT_GE(whole.involuntary_switches, samples[2].involuntary_switches);
  EXPECT_GE(whole.run_delay_ns, 0);
}

TEST(LaneRunnerUsage, ASerialRunMeasuresEveryStageOnTheCallingThread) {
  Chain c;
  c.add("ground", Work::kSleep, 10'000'000);
  c.add("road", Work::kSpin, 5'000'000);
  c.add("reachable", Work::kNothing, 0);
  LaneRunner runner(c.stages, nullptr, {});
  ASSERT_FALSE(runner.forks());
  Frame frame;
  std::vector<StageSample> samples(3, StageSample{-1, -1, -1});
  (void)runner.run_measured(frame, samples);
  for (auto* s : c.by_index) EXPECT_EQ(s->ran_on(), std::this_thread::get_id());
  EXPECT_GE(samples[0].wall_ns, 10'000'000);
  EXPECT_LT(samples[0].cpu_ns, 5'000'000);
  EXPECT_GT(samples[1].cpu_ns, 0);
  EXPECT_GE(samples[2].wall_ns, 0);
}

TEST(LaneRunnerUsage, TooSmallASpanRunsUnmeasured) {
  Chain c;
  c.add("ground", Work::kNothing, 0);
  c.add("road", Work::kNothing, 0);
  c.add("reachable", Work::kNothing, 0);
  Lane lane;
  LaneRunner runner(c.stages, &lane, {});
  Frame frame;
  std::vector<StageSample> samples(2, StageSample{-1, -1, -1});
  const ChainSample whole = runner.run_measured(frame, samples);
  EXPECT_EQ(whole.involuntary_switches, 0);
  EXPECT_EQ(whole.run_delay_ns, 0);
  for (const auto& s : samples) EXPECT_EQ(s.wall_ns, -1);
  EXPECT_EQ(c.by_index[2]->ran_on(), lane.thread().get_id());  // it ran all the same
}

// The lane shares one core with a spinning thread while its stage spins: the scheduler takes turns, so the lane is
// preempted, and the run's count (what the runtime calls a preempted scan) includes it although the perception
// thread itself only waited.
TEST(LaneRunnerUsage, TheLanesPreemptionCountsForTheRun) {
  const int core = test::first_allowed_core();
  ASSERT_GE(core, 0);
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(core, &one);

  Chain c;
  c.add("road", Work::kNothing, 0);
  c.add("reachable", Work::kSpin, 100'000'000);
  Lane lane;
  ASSERT_EQ(pthread_setaffinity_np(lane.thread().native_handle(), sizeof(one), &one), 0);
  std::atomic<bool> stop{false};
  std::thread rival([&] {
    (void)pthread_setaffinity_np(pthread_self(), sizeof(one), &one);
    volatile uint64_t sink = 0;
    while (!stop.load(std::memory_order_relaxed)) sink = sink + 1;
  });
  LaneRunner runner(c.stages, &lane, {});
  Frame frame;
  std::vector<StageSample> samples(2);
  const ChainSample whole = runner.run_measured(frame, samples);
  stop = true;
  rival.join();
  EXPECT_GT(samples[1].involuntary_switches, 0);
  EXPECT_GE(whole.involuntary_switches, samples[1].involuntary_switches);
  // Sharing the core, the lane got only part of the wall time, and stood in the run queue for the rest.
  EXPECT_LT(samples[1].cpu_ns, samples[1].wall_ns);
  if (thread_run_delay_ns() > 0) {  // 0 = this kernel has no schedstat
    EXPECT_GT(whole.run_delay_ns, 0);
  }
}

}  // namespace
}  // namespace drivable::pipeline::runtime
