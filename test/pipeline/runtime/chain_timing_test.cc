// ChainTiming and the report's CPU rows on hand-built scans whose answers follow from the numbers in the comments:
// 10 scans of a two-stage chain, the first 3 preempted (and slow), the other 7 not.
#include "pipeline/runtime/chain_timing.h"

#include <array>
#include <string>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "pipeline/runtime/latency_report.h"

namespace drivable::pipeline::runtime {
namespace {

constexpr int kScans = 10, kPreempted = 3;

LatencyReport report_of(const ChainTiming& t) {
  LatencyReport r;
  for (std::size_t k = 0; k < t.stages(); ++k) r.stages.push_back({k == 0 ? "a" : "b", t.stage_wall(k), 0});
  for (std::size_t k = 0; k < t.stages(); ++k) r.stage_cpu.push_back({k == 0 ? "a" : "b", t.stage_cpu(k), t.stage_preempted(k)});
  r.chain = t.chain();
  r.scans_processed = kScans;
  return r;
}

// Scan i: stage "a" 1.0 ms wall, 0.8 ms CPU; stage "b" 2.0 ms wall, 1.0 ms CPU (+0.5 ms when i is odd), preempted
// (one involuntary switch) in scans 0..2, which then take 20 ms of chain wall time instead of 3.5 ms.
void record_hand_built(ChainTiming& t) {
  for (int i = 0; i < kScans; ++i) {
    const bool preempted = i < kPreempted;
    const std::array<StageSample, 2> s = {StageSample{1'000'000, 800'000, 0},
                                          StageSample{2'000'000, 1'000'000 + (i % 2) * 500'000, preempted ? 1 : 0}};
    // Run delay: 16.5 ms when preempted (the 20 ms less the 3.5 ms of work), else 0.
    t.record(s, preempted ? 20'000'000 : 3'500'000,
             ChainSample{preempted ? 1 : 0, preempted ? 16'500'000 : 0});
  }
}

LatencyReport hand_built_report() {
  ChainTiming t(2);
  record_hand_built(t);
  return report_of(t);
}

// Histogram values come back as the middle of a bucket under 1 % wide: compare within 1 %.
void expect_within_1pct(double got, double want) { EXPECT_NEAR(got, want, 0.01 * want) << want; }

TEST(ChainTiming, ChainCpuIsTheSumOfTheStagesAndPreemptedScansAreLeftOutOfTheUnpreemptedWall) {
  ChainTiming t(2);
  record_hand_built(t);
  const ChainTimes c = t.chain();
  EXPECT_EQ(c.scans(), uint64_t{kScans});
  EXPECT_EQ(c.preempted, uint64_t{kPreempted});
  EXPECT_DOUBLE_EQ(c.preempted_share(), 0.3);
  // CPU per scan: 0.8 + 1.0 = 1.8 ms (even i, 5 scans) or 2.3 ms (odd i, 5 scans).
  EXPECT_EQ(c.cpu.count, uint64_t{kScans});
  expect_within_1pct(static_cast<double>(c.cpu.min_ns), 1.8e6);
  expect_within_1pct(static_cast<double>(c.cpu.max_ns), 2.3e6);
  expect_within_1pct(c.cpu.mean_ns(), 2.05e6);
  // Wall: p99 of all scans is a preempted one (20 ms); the unpreempted 7 are all 3.5 ms.
  expect_within_1pct(static_cast<double>(c.wall.percentile_ns(99)), 20e6);
  EXPECT_EQ(c.wall_unpreempted.count, uint64_t{kScans - kPreempted});
  expect_within_1pct(static_cast<double>(c.wall_unpreempted.percentile_ns(99)), 3.5e6);
  EXPECT_EQ(c.waited.count, uint64_t{kScans});
  EXPECT_EQ(c.waited.min_ns, 0);
  expect_within_1pct(static_cast<double>(c.waited.percentile_ns(99)), 16.5e6);
  EXPECT_EQ(c.waited.percentile_ns(50), 0);
  EXPECT_EQ(t.stage_preempted(0), 0u);
  EXPECT_EQ(t.stage_preempted(1), uint64_t{kPreempted});
  expect_within_1pct(static_cast<double>(t.stage_wall(1).percentile_ns(50)), 2e6);
  expect_within_1pct(static_cast<double>(t.stage_cpu(0).percentile_ns(50)), 0.8e6);
}

TEST(ChainTiming, AnEmptyChainReportsNoShare) {
  const ChainTiming t(3);
  EXPECT_EQ(t.chain().scans(), 0u);
  EXPECT_DOUBLE_EQ(t.chain().preempted_share(), 0.0);
}

TEST(LatencyReportCpu, JsonCarriesCpuRowsAndThePreemption) {
  const YAML::Node j = YAML::Load(format_report_json(hand_built_report()));
  EXPECT_EQ(j["preemption"]["scans"].as<uint64_t>(), uint64_t{kScans});
  EXPECT_EQ(j["preemption"]["preempted"].as<uint64_t>(), uint64_t{kPreempted});
  EXPECT_NEAR(j["preemption"]["share"].as<double>(), 0.3, 1e-9);
  expect_within_1pct(j["preemption"]["unpreempted_chain_p99_us"].as<double>(), 3500.0);
  expect_within_1pct(j["chain"]["p99_us"].as<double>(), 20000.0);
  expect_within_1pct(j["preemption"]["waited_p99_us"].as<double>(), 16500.0);
  EXPECT_EQ(j["waited"]["count"].as<uint64_t>(), uint64_t{kScans});
  EXPECT_EQ(j["chain_unpreempted"]["count"].as<uint64_t>(), uint64_t{kScans - kPreempted});
  expect_within_1pct(j["cpu"]["chain"]["max_us"].as<double>(), 2300.0);
  EXPECT_EQ(j["cpu"]["chain"]["preempted"].as<uint64_t>(), uint64_t{kPreempted});
  expect_within_1pct(j["cpu"]["stages"]["a"]["p50_us"].as<double>(), 800.0);
  EXPECT_EQ(j["cpu"]["stages"]["a"]["preempted"].as<uint64_t>(), 0u);
  EXPECT_EQ(j["cpu"]["stages"]["b"]["preempted"].as<uint64_t>(), uint64_t{kPreempted});
  // The wall rows are still there, unchanged in shape.
  expect_within_1pct(j["stages"]["b"]["p50_us"].as<double>(), 2000.0);
}

TEST(LatencyReportCpu, TextHasACpuTableAndThePreemptedLine) {
  const std::string t = format_report_text(hand_built_report());
  EXPECT_NE(t.find("\ncpu (us) "), std::string::npos);
  EXPECT_NE(t.find("\nchain wall (us) "), std::string::npos);
  EXPECT_NE(t.find("\nunpreempted "), std::string::npos);
  EXPECT_NE(t.find("\nwaited for cpu "), std::string::npos);
  EXPECT_NE(t.find("preempted: 3 of 10 scans (30.0 %)"), std::string::npos) << t;
  // The wall table comes first and keeps its header.
  EXPECT_LT(t.find("latency (us)"), t.find("cpu (us)"));
}

TEST(LatencyReportCpu, SvgHasASecondPlotForCpuTime) {
  const std::string s = format_report_svg(hand_built_report());
  EXPECT_NE(s.find("Thread CPU time per stage"), std::string::npos);
  std::size_t curves = 0;
  for (std::size_t p = s.find("<polyline"); p != std::string::npos; p = s.find("<polyline", p + 1)) ++curves;
  // Wall plot: a, b, chain, chain unpreempted (end_to_end is empty); CPU plot: a, b, chain.
  EXPECT_EQ(curves, 7u);
}

TEST(LatencyReportCpu, AReportWithoutCpuTimesKeepsItsShapeAndHasZeroedKeys) {
  LatencyReport r;
  r.scans_processed = 1;
  const std::string t = format_report_text(r);
  EXPECT_EQ(t.find("cpu (us)"), std::string::npos);
  const YAML::Node j = YAML::Load(format_report_json(r));
  EXPECT_EQ(j["preemption"]["scans"].as<uint64_t>(), 0u);
  EXPECT_EQ(j["cpu"]["chain"]["count"].as<uint64_t>(), 0u);
  EXPECT_TRUE(j["cpu"]["stages"].IsMap());
  EXPECT_EQ(format_report_svg(r).find("Thread CPU time"), std::string::npos);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
