#include "pipeline/runtime/chain_timing.h"

#include <algorithm>

namespace drivable::pipeline::runtime {

ChainTiming::ChainTiming(std::size_t stages) : preempted_(std::make_unique<std::atomic<uint64_t>[]>(stages)) {
  for (std::size_t k = 0; k < stages; ++k) {
    wall_.push_back(std::make_unique<LatencyHistogram>());
    cpu_.push_back(std::make_unique<LatencyHistogram>());
    preempted_[k].store(0, std::memory_order_relaxed);
  }
}

void ChainTiming::record(std::span<const StageSample> samples, int64_t chain_wall_ns, const ChainSample& whole) noexcept {
  int64_t cpu_ns = 0;
  const std::size_t n = std::min(samples.size(), wall_.size());
  for (std::size_t k = 0; k < n; ++k) {
    const StageSample& s = samples[k];
    wall_[k]->record(s.wall_ns);
    cpu_[k]->record(s.cpu_ns);
    if (s.involuntary_switches > 0) preempted_[k].fetch_add(1, std::memory_order_relaxed);
    cpu_ns += s.cpu_ns;
  }
  chain_wall_.record(chain_wall_ns);
  chain_cpu_.record(cpu_ns);
  chain_waited_.record(whole.run_delay_ns);
  if (whole.involuntary_switches > 0) {
    chain_preempted_.fetch_add(1, std::memory_order_relaxed);
  } else {
    chain_unpreempted_.record(chain_wall_ns);
  }
}

ChainTimes ChainTiming::chain() const noexcept {
  ChainTimes c;
  // Read one after the other while scans go on: the figures may be one scan apart (a report, not a measurement).
  c.preempted = chain_preempted_.load(std::memory_order_relaxed);
  c.wall = chain_wall_.snapshot();
  c.cpu = chain_cpu_.snapshot();
  c.wall_unpreempted = chain_unpreempted_.snapshot();
  c.waited = chain_waited_.snapshot();
  return c;
}

}  // namespace drivable::pipeline::runtime
