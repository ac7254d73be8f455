// Per-scan timing of the perception chain, kept as histograms: each stage's wall time and thread CPU time, how
// often each stage's thread was preempted, and the chain as a whole (wall, CPU summed over the stages, wall of the
// scans that were never preempted). The numbers behind the report's CPU rows and "preempted:" line
// (docs/runtime.md, "CPU time and preemption").
//
// Construction allocates (setup); record() is hot path (relaxed atomics only, one writer: the perception thread);
// the snapshots may run on any thread at any time.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "pipeline/runtime/latency_histogram.h"
#include "pipeline/runtime/latency_report.h"
#include "pipeline/runtime/stage_lanes.h"

namespace drivable::pipeline::runtime {

class ChainTiming {
 public:
  explicit ChainTiming(std::size_t stages);

  // One scan: samples[k] of stage k (size = stages()), the chain's wall time (perception took the scan -> last
  // stage done) and what its threads saw over the whole chain (LaneRunner::run_measured). The chain's CPU time is
  // the sum of the stages' CPU times; the scan counts as preempted when it had an involuntary switch.
  void record(std::span<const StageSample> samples, int64_t chain_wall_ns, const ChainSample& whole) noexcept;

  [[nodiscard]] std::size_t stages() const noexcept { return wall_.size(); }
  [[nodiscard]] HistogramSnapshot stage_wall(std::size_t k) const noexcept { return wall_[k]->snapshot(); }
  [[nodiscard]] HistogramSnapshot stage_cpu(std::size_t k) const noexcept { return cpu_[k]->snapshot(); }
  // Scans during which stage k's thread was switched out involuntarily.
  [[nodiscard]] uint64_t stage_preempted(std::size_t k) const noexcept {
    return preempted_[k].load(std::memory_order_relaxed);
  }
  [[nodiscard]] ChainTimes chain() const noexcept;

 private:
  std::vector<std::unique_ptr<LatencyHistogram>> wall_, cpu_;
  std::unique_ptr<std::atomic<uint64_t>[]> preempted_;
  LatencyHistogram chain_wall_, chain_cpu_, chain_unpreempted_, chain_waited_;
  std::atomic<uint64_t> chain_preempted_{0};
};

}  // namespace drivable::pipeline::runtime
