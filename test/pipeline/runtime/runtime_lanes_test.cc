// The runtime with the perception chain on two lanes (stage_lanes.h): the output stream is byte-identical to the
// one-lane run, and the report keeps one meaningful row per stage. The figures of docs/runtime.md ("Lanes") come
// from the DISABLED_ measurement, run by hand on a Release build with a simulated HDL-64E capture:
//   drivable-sim --scene test/scenes/urban-curbs.yaml --sensor hdl64e-s2 --frames 30 --out D
//   DRIVABLE_LANES_PCAP=D/capture.pcap runtime_lanes_test --gtest_also_run_disabled_tests --gtest_filter='*Measure*'
#include <cstdio>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "config/loader.h"
#include "pipeline/runtime/runtime.h"
#include "pipeline/runtime/sensor_setup.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/runtime/synthetic_capture.h"

namespace drivable::pipeline::runtime {
namespace {

struct ReplayRun {
  RuntimeStatus status;
  LatencyReport report;
  std::vector<uint8_t> output;
};

ReplayRun replay_synthetic(int lanes) {
  static const auto capture = [] {
    const auto p = test::temp_path("lanes-vlp16.pcap");
    test::write_vlp16_capture(p, 8);
    return p;
  }();
  config::Config c = config::default_config_for_sensor("vlp16", "");
  c.sensors[0].mount = config::Pose{0.0, 0.0, 1.8, 0.0, 0.0, 0.0};  // the synthetic sensor's height
  c.output.port = 47403;
  c.runtime.frames = 4;
  c.runtime.lock_memory = false;
  std::vector<SensorSetup> sensors = make_sensor_setups(c);
  const auto geometry = sensors[0].geometry;
  const auto out = test::temp_path("lanes-" + std::to_string(lanes) + ".pcap");
  RuntimeOptions o;
  o.output_pcap = out.string();
  o.lock_memory = false;
  o.place_threads = false;
  o.lanes = lanes;
  Runtime rt(c, std::move(sensors), [geometry](const config::Config& cfg) { return make_perception_stages(cfg, geometry); }, o);
  rt.start();
  rt.replay({capture.string(), 0.0, ""});
  rt.wait();
  ReplayRun r{rt.status(), rt.report(), {}};
  r.output = test::read_file(out);
  return r;
}

const StageLatency* row(const LatencyReport& r, const std::string& name) {
  for (const auto& s : r.stages)
    if (s.name == name) return &s;
  return nullptr;
}

TEST(RuntimeLanes, TwoLanesSendTheBytesOfOneLane) {
  const ReplayRun one = replay_synthetic(1);
  const ReplayRun two = replay_synthetic(2);
  ASSERT_GT(one.status.scans_processed, 5u);
  EXPECT_EQ(two.status.scans_processed, one.status.scans_processed);
  ASSERT_GT(one.output.size(), 1000u);
  EXPECT_TRUE(one.output == two.output) << "output streams differ: " << one.output.size() << " vs " << two.output.size()
                                        << " bytes";
}

TEST(RuntimeLanes, ReportKeepsARowPerStageWithEveryScan) {
  const ReplayRun two = replay_synthetic(2);
  for (const char* name : {"ground", "road", "reachable", "fusion"}) {
    const StageLatency* s = row(two.report, name);
    ASSERT_NE(s, nullptr) << name;
    EXPECT_EQ(s->histogram.count, two.status.scans_processed) << name;
    EXPECT_GT(s->histogram.min_ns, 0) << name;  // a real duration, not a zero left by the fork
  }
}

// Not a test: the replay report of a capture at recorded pace, one lane then two, three times interleaved.
TEST(RuntimeLanes, DISABLED_MeasureEndToEndOneVsTwoLanes) {
  const char* pcap = std::getenv("DRIVABLE_LANES_PCAP");
  if (pcap == nullptr) GTEST_SKIP() << "set DRIVABLE_LANES_PCAP to a drivable-sim hdl64e-s2 capture";
  config::Config c = config::default_config_for_sensor("hdl64e-s2", "");
  c.sensors[0].mount = config::Pose{0.0, 0.0, 1.8, 0.0, 0.0, 0.0};
  c.runtime.lock_memory = false;
  for (int round = 0; round < 3; ++round) {
    for (const int lanes : {1, 2}) {
      auto sensors = make_sensor_setups(c);
      const auto geometry = sensors.front().geometry;
      RuntimeOptions o;
      o.send_network = false;
      o.lock_memory = false;
      o.lanes = lanes;
      Runtime rt(c, std::move(sensors),
                 [geometry](const config::Config& cfg) { return make_perception_stages(cfg, geometry); }, o);
      rt.start();
      rt.replay({pcap, 1.0, ""});
      rt.wait();
      const LatencyReport rep = rt.report();
      std::printf("lanes %d: e2e p50 %.2f ms p99 %.2f ms (%llu scans, %llu dropped)", lanes,
                  static_cast<double>(rep.end_to_end.percentile_ns(50)) / 1e6,
                  static_cast<double>(rep.end_to_end.percentile_ns(99)) / 1e6,
                  static_cast<unsigned long long>(rep.scans_processed),
                  static_cast<unsigned long long>(rep.scans_dropped));
      for (const auto& s : rep.stages)
        std::printf(" %s %.2f", s.name.c_str(), static_cast<double>(s.histogram.percentile_ns(50)) / 1e6);
      std::printf("\n");
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline::runtime
