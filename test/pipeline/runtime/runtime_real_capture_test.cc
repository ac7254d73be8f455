// The bundled HDL-32E capture (VeloView Monterey, a vehicle roof) through the whole pipeline with the real
// perception stages: every scan becomes a frame at --speed max, the receiver reassembles every frame of the output
// capture. The functional test uses a 60 m x 60 m grid to stay fast in Debug builds; the figures (latency at recorded
// pace, bytes per frame of the default 500 x 750 grid) come from the DISABLED_ measurement, run by hand on a Release
// build: runtime_real_capture_test --gtest_also_run_disabled_tests --gtest_filter='*Measure*'.
#include <cstdio>

#include <gtest/gtest.h>

#include "drivers/common/pcap_reader.h"
#include "pipeline/output/grid_receiver.h"
#include "pipeline/runtime/runtime.h"
#include "pipeline/runtime/sensor_setup.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/runtime/synthetic_capture.h"
#include "test/support/test_paths.h"

namespace drivable::pipeline::runtime {
namespace {

config::Config monterey_config(const std::filesystem::path& calibration, bool small_grid) {
  config::Config c;
  if (small_grid) {
    c.grid.rows = 300;
    c.grid.cols = 300;
    c.grid.vehicle_row = 150;
    c.grid.vehicle_col = 150;
  }
  config::SensorConfig s;
  s.id = "roof";
  s.model = "hdl32e";
  s.calibration = calibration.string();
  s.rpm = 702.0;  // 11.7 Hz (MANIFEST)
  s.mount = config::Pose{0.0, 0.0, 2.0, 0.0, 0.0, 0.0};
  c.sensors.push_back(s);
  c.output.port = 47402;
  c.runtime.lock_memory = false;
  c.runtime.threads = {{"ingest", 0, 0}, {"perception", 1, 0}, {"output", 1, 0}};
  return c;
}

StageFactory perception_for(const config::Config& c) {
  const auto geometry = make_sensor_setups(c).front().geometry;
  return [geometry](const config::Config& cfg) { return make_perception_stages(cfg, geometry); };
}

TEST(RealCapture, MontereyBecomesAStreamTheReceiverReassembles) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  DRIVABLE_REQUIRE_REAL_CAPTURE(calib, "velodyne-hdl32e/calib__ros-velodyne__32db.yaml");
  const auto c = monterey_config(calib, true);
  const auto out = test::temp_path("monterey-grid.pcap");
  RuntimeOptions o;
  o.output_pcap = out.string();
  o.lock_memory = false;
  RuntimeStatus st;
  {
    Runtime rt(c, make_sensor_setups(c), perception_for(c), o);
    rt.start();
    rt.replay({pcap.string(), 0.0, ""});
    rt.wait();
    st = rt.status();
    std::printf("--speed max:\n%s", format_report_text(rt.report()).c_str());
  }
  EXPECT_TRUE(st.source_error.empty()) << st.source_error;
  EXPECT_EQ(st.sensors[0].packets, 2702u);  // every data packet of the capture (MANIFEST)
  EXPECT_GE(st.scans_in, 17u);              // 17 full rotations + partial ends
  EXPECT_EQ(st.scans_processed, st.scans_in);
  EXPECT_EQ(st.frames_sent, st.scans_in);

  auto opened = drivers::PcapReader::open(out.string());
  ASSERT_TRUE(opened.ok()) << opened.error;
  output::GridReceiver rx;
  drivers::Packet p;
  uint64_t frames = 0, bytes = 0, obstacle = 0, drivable = 0;
  while (opened.reader->next(p) == drivers::ReadStatus::kPacket) {
    if (rx.accept(p.payload) != output::ReceiveStatus::kFrameComplete) continue;
    ++frames;
    bytes += rx.frame().datagram_bytes;
    for (const auto v : rx.frame().cls) {
      obstacle += v == static_cast<uint8_t>(CellClass::kObstacle);
      drivable += v == static_cast<uint8_t>(CellClass::kDrivable);
    }
  }
  rx.flush();
  EXPECT_EQ(frames, st.frames_sent);
  EXPECT_EQ(rx.counters().frames_incomplete + rx.counters().frames_corrupt + rx.counters().bad_datagrams, 0u);
  EXPECT_GT(drivable, 0u);
  EXPECT_GT(obstacle, 0u);
  std::printf("monterey: %llu frames, %.0f bytes per frame on the wire\n", static_cast<unsigned long long>(frames),
              frames == 0 ? 0.0 : static_cast<double>(bytes) / static_cast<double>(frames));
}

TEST(RealCapture, DISABLED_MeasureLatencyAndBytesPerFrame) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(pcap, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  DRIVABLE_REQUIRE_REAL_CAPTURE(calib, "velodyne-hdl32e/calib__ros-velodyne__32db.yaml");
  const auto c = monterey_config(calib, false);
  for (const double speed : {0.0, 1.0}) {
    RuntimeOptions o;
    o.lock_memory = false;
    Runtime rt(c, make_sensor_setups(c), perception_for(c), o);
    rt.start();
    rt.replay({pcap.string(), speed, ""});
    rt.wait();
    const auto st = rt.status();
    const auto rep = rt.report();
    std::printf("--speed %s:\n%s%s\n", speed == 0.0 ? "max" : "1 (recorded pace)", format_report_text(rep).c_str(),
                format_report_json(rep).c_str());
    EXPECT_EQ(st.scans_processed + st.scans_dropped_behind + st.scans_dropped_no_frame, st.scans_in);
    EXPECT_EQ(rep.end_to_end.count, st.scans_processed);
  }
}

}  // namespace
}  // namespace drivable::pipeline::runtime
