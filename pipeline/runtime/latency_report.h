// The latency report of a run, on exit and on demand (SIGUSR1): a text table, JSON (--report FILE.json) and an
// SVG plot of each stage's latency distribution, and beside the wall times each stage's thread CPU time and how
// many scans were preempted (docs/runtime.md, "CPU time and preemption"). Report code: allocates, never runs on
// the hot path.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/runtime/latency_histogram.h"

namespace drivable::pipeline::runtime {

struct StageLatency {
  std::string name;
  HistogramSnapshot histogram;
  uint64_t dropped = 0;  // scans dropped at the input of this stage
};

// Thread CPU time of one row (a perception stage or output), read in the thread that ran it.
struct StageCpu {
  std::string name;
  HistogramSnapshot cpu;   // CPU time per scan, ns
  uint64_t preempted = 0;  // scans during which that thread was switched out involuntarily in this row
};

// The perception chain of a scan as a whole: perception took the scan -> its last stage was done.
struct ChainTimes {
  HistogramSnapshot wall;              // every scan
  HistogramSnapshot cpu;               // sum of the stages' thread CPU times (both lanes)
  HistogramSnapshot wall_unpreempted;  // wall time of the scans whose threads were never switched out
  HistogramSnapshot waited;            // time the chain's threads stood runnable without a CPU (run delay), ns
  uint64_t preempted = 0;              // scans with an involuntary switch on the perception thread or the lane

  [[nodiscard]] uint64_t scans() const noexcept { return wall.count; }
  // preempted / scans; 0 when no scan was measured.
  [[nodiscard]] double preempted_share() const noexcept;
};

struct LatencyReport {
  HistogramSnapshot end_to_end;  // last packet of the rotation -> last datagram of its grid handed to the kernel
  std::vector<StageLatency> stages;
  uint64_t scans_processed = 0;
  uint64_t scans_dropped = 0;
  uint64_t scans_incomplete = 0;
  uint64_t output_frames = 0;
  uint64_t output_datagrams = 0;
  uint64_t output_bytes = 0;
  std::vector<std::pair<std::string, uint64_t>> drops_by_kind;  // every drop counter by name, for diagnosis
  std::vector<StageCpu> stage_cpu;  // the stage rows that have a CPU time (not queue), in report order
  ChainTimes chain;
};

// Fixed-width table: one row per stage and end to end; times in microseconds. Then, when CPU times were measured,
// a second table of CPU time per stage row and for the chain (last column: scans preempted in that row), the
// chain's wall time over all and over unpreempted scans, the time it waited for a CPU, and a "preempted:" line.
[[nodiscard]] std::string format_report_text(const LatencyReport& report);
// {"end_to_end": {...}, "stages": {NAME: {...}}, "scans": {...}, "output": {...}, "drops": {...},
//  "chain": {...}, "chain_unpreempted": {...}, "cpu": {"chain": {...}, "stages": {NAME: {... "preempted"}}},
//  "waited": {...}, "preemption": {"scans", "preempted", "share", "unpreempted_chain_p99_us", "waited_p99_us"}};
// each latency object: count, min_us, p50_us, p90_us, p99_us, p999_us, max_us, mean_us (+ dropped for stages).
[[nodiscard]] std::string format_report_json(const LatencyReport& report);
// Cumulative distribution per stage and end to end on a logarithmic latency axis (1 us .. 10 s), the chain's wall
// time (all scans and unpreempted) when measured; below it a second plot of the CPU times per row and the chain.
[[nodiscard]] std::string format_report_svg(const LatencyReport& report);

}  // namespace drivable::pipeline::runtime
