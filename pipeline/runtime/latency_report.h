// The latency report of a run, on exit and on demand (SIGUSR1): a text table, JSON (--report FILE.json) and an
// SVG plot of each stage's latency distribution. Report code: allocates, never runs on the hot path.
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
};

// Fixed-width table: one row per stage and end to end; times in microseconds.
[[nodiscard]] std::string format_report_text(const LatencyReport& report);
// {"end_to_end": {...}, "stages": {NAME: {...}}, "scans": {...}, "output": {...}, "drops": {...}};
// each latency object: count, min_us, p50_us, p90_us, p99_us, p999_us, max_us, mean_us (+ dropped for stages).
[[nodiscard]] std::string format_report_json(const LatencyReport& report);
// Cumulative distribution per stage and end to end on a logarithmic latency axis (1 us .. 10 s).
[[nodiscard]] std::string format_report_svg(const LatencyReport& report);

}  // namespace drivable::pipeline::runtime
