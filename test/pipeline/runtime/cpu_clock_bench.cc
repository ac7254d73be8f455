// What the CPU-time report costs: one reading of each thread clock (cpu_clock.h; each is a syscall), and a measured
// vs an unmeasured run of a chain of empty stages, whose difference is the measurement per scan (two readings per
// stage boundary plus the lane's). By hand on a Release build: `cpu_clock_bench --benchmark_repetitions=3`.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "pipeline/runtime/cpu_clock.h"
#include "pipeline/runtime/stage_lanes.h"

namespace drivable::pipeline::runtime {
namespace {

void BM_ThreadCpuNs(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(thread_cpu_ns());
}
BENCHMARK(BM_ThreadCpuNs);

void BM_ThreadInvoluntarySwitches(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(thread_involuntary_switches());
}
BENCHMARK(BM_ThreadInvoluntarySwitches);

void BM_MonotonicNs(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(monotonic_ns());
}
BENCHMARK(BM_MonotonicNs);

class EmptyStage final : public Stage {
 public:
  explicit EmptyStage(std::string name) : name_(std::move(name)) {}
  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  void process(Frame& frame) noexcept override { benchmark::DoNotOptimize(&frame); }

 private:
  std::string name_;
};

// The daemon's eight stages, empty, serial (the lane's hand-off would dominate): 0 = run(frame, {}) without
// clocks, 1 = run(frame, wall_ns) as before, 2 = run_measured (wall + CPU + switches).
void BM_EmptyChain(benchmark::State& state) {
  StageList stages;
  for (const char* n : {"deskew", "mount", "elevation", "ground", "road", "reachable", "fusion", "grid"}) {
    stages.push_back(std::make_unique<EmptyStage>(n));
  }
  LaneRunner runner(stages, nullptr, {});
  Frame frame;
  std::vector<int64_t> wall(stages.size());
  std::vector<StageSample> samples(stages.size());
  const int64_t mode = state.range(0);
  for (auto _ : state) {
    if (mode == 0) runner.run(frame, {});
    if (mode == 1) runner.run(frame, wall);
    if (mode == 2) benchmark::DoNotOptimize(runner.run_measured(frame, samples));
  }
}
BENCHMARK(BM_EmptyChain)->Arg(0)->Arg(1)->Arg(2);

}  // namespace
}  // namespace drivable::pipeline::runtime
