// Benchmark helper: the wall time of each timed step of a Google Benchmark loop, reported as the p50 / p99 counters
// (milliseconds) the perception and lane benchmarks print beside the mean. Keeps the first 100000 steps.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

namespace drivable::test {

class IterationTimes {
 public:
  IterationTimes() { ms_.reserve(100000); }

  // Runs `step` and records how long it took.
  template <class Step>
  void time(Step&& step) {
    const auto t0 = std::chrono::steady_clock::now();
    step();
    if (ms_.size() < ms_.capacity())
      ms_.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }

  // Runs `prepare` with the benchmark's timing paused (loading the next input), then times `step`.
  template <class Prepare, class Step>
  void time_after(benchmark::State& state, Prepare&& prepare, Step&& step) {
    state.PauseTiming();
    prepare();
    state.ResumeTiming();
    time(step);
  }

  // Sets state.counters p50_ms and p99_ms (nothing when no step was timed).
  void report(benchmark::State& state) {
    if (ms_.empty()) return;
    std::sort(ms_.begin(), ms_.end());
    state.counters["p50_ms"] = ms_[ms_.size() / 2];
    state.counters["p99_ms"] = ms_[std::min(ms_.size() - 1, ms_.size() * 99 / 100)];
  }

 private:
  std::vector<double> ms_;
};

}  // namespace drivable::test
