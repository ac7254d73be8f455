// The whole pipeline on a synthetic VLP-16 capture: every scan processed at --speed max, the output pcap
// reassembles into one grid frame per scan, the output is byte-identical across runs with different thread
// placement, drop-oldest under a paced replay, live reconfiguration, status and report figures.
#include <cstdio>
#include <memory>

#include <gtest/gtest.h>

#include "drivers/common/pcap_reader.h"
#include "pipeline/output/crc32c.h"
#include "pipeline/output/grid_receiver.h"
#include "test/pipeline/runtime/synthetic_capture.h"

namespace drivable::pipeline::runtime {
namespace {

constexpr int kRotations = 12;

config::Config test_config(int ingest_core, int perception_core, int output_core) {
  config::Config c;
  c.output.port = 47400;  // sent to 127.0.0.1; nobody listens, the pcap is what the tests read
  c.runtime.frames = 4;
  c.runtime.lock_memory = false;
  c.runtime.threads = {{"ingest", ingest_core, 0}, {"perception", perception_core, 0}, {"output", output_core, 0}};
  return c;
}

struct Capture {
  std::filesystem::path path;
  std::size_t packets = 0;
};

const Capture& capture() {
  static const Capture c = [] {
    Capture k;
    k.path = test::temp_path("vlp16.pcap");
    k.packets = test::write_vlp16_capture(k.path, kRotations);
    return k;
  }();
  return c;
}

std::vector<SensorSetup> one_sensor() {
  std::vector<SensorSetup> v;
  v.push_back(test::vlp16_setup());
  return v;
}

StageFactory project_only() {
  return [](const config::Config&) {
    StageList l;
    l.push_back(std::make_unique<test::ProjectStage>());
    return l;
  };
}

struct RunResult {
  RuntimeStatus status;
  LatencyReport report;
  std::vector<uint8_t> output;
};

RunResult run_replay(const config::Config& c, const std::string& out_name, double speed = 0.0,
                     const StageFactory& stages = project_only()) {
  const auto out = test::temp_path(out_name);
  RuntimeOptions o;
  o.output_pcap = out.string();
  o.lock_memory = false;
  Runtime rt(c, one_sensor(), stages, o);
  rt.start();
  ReplayRequest rq;
  rq.pcap_path = capture().path.string();
  rq.speed = speed;
  rt.replay(rq);
  rt.wait();
  RunResult r{rt.status(), rt.report(), {}};
  r.output = test::read_file(out);
  return r;
}

TEST(RuntimeReplay, EveryScanAtMaxSpeedBecomesOneFrame) {
  const auto r = run_replay(test_config(0, 1, 1), "max.pcap");
  ASSERT_TRUE(r.status.finished);
  EXPECT_TRUE(r.status.source_error.empty()) << r.status.source_error;
  ASSERT_EQ(r.status.sensors.size(), 1u);
  EXPECT_EQ(r.status.sensors[0].packets, capture().packets);
  // 12 rotations from azimuth 0: 11 cut at the wrap plus the last flushed at the end (maybe a sliver).
  EXPECT_GE(r.status.scans_in, static_cast<uint64_t>(kRotations - 1));
  EXPECT_LE(r.status.scans_in, static_cast<uint64_t>(kRotations + 1));
  EXPECT_EQ(r.status.scans_processed, r.status.scans_in);
  EXPECT_EQ(r.status.scans_dropped_behind + r.status.scans_dropped_no_frame, 0u);
  EXPECT_EQ(r.status.frames_sent, r.status.scans_processed);
  EXPECT_EQ(r.status.encode_errors, 0u);
  EXPECT_EQ(r.status.pose_source, PoseSource::kNone);
  EXPECT_EQ(r.status.invalid_poses, r.status.frames_sent);

  // The output capture reassembles into exactly one frame per scan, in sequence order, with content.
  auto opened = drivers::PcapReader::open(test::temp_path("max.pcap").string(), {47400});
  ASSERT_TRUE(opened.ok()) << opened.error;
  output::GridReceiver rx;
  drivers::Packet p;
  uint64_t frames = 0;
  std::size_t datagrams = 0;
  while (opened.reader->next(p) == drivers::ReadStatus::kPacket) {
    ++datagrams;
    EXPECT_LE(p.payload.size(), 1472u);
    if (rx.accept(p.payload, p.time_ns) == output::ReceiveStatus::kFrameComplete) {
      EXPECT_EQ(rx.frame().header.sequence, frames);
      std::size_t obstacle = 0, drivable = 0;
      for (const auto v : rx.frame().cls) {
        obstacle += v == static_cast<uint8_t>(CellClass::kObstacle);
        drivable += v == static_cast<uint8_t>(CellClass::kDrivable);
      }
      if (rx.frame().header.flags & output::kFlagScanComplete) {
        EXPECT_GT(obstacle, 50u) << frames;  // box and wall
        EXPECT_GT(drivable, 500u) << frames;  // ground rings
      }
      ++frames;
    }
  }
  EXPECT_EQ(frames, r.status.frames_sent);
  EXPECT_EQ(datagrams, r.status.datagrams);
  EXPECT_EQ(rx.counters().bad_datagrams + rx.counters().frames_corrupt + rx.counters().frames_incomplete, 0u);

  const auto& rep = r.report;
  EXPECT_EQ(rep.end_to_end.count, r.status.frames_sent);
  ASSERT_EQ(rep.stages.size(), 3u);  // queue, project, output
  EXPECT_EQ(rep.stages[1].name, "project");
  EXPECT_EQ(rep.stages[1].histogram.count, r.status.scans_processed);
  EXPECT_GE(rep.end_to_end.percentile_ns(50), rep.stages[1].histogram.percentile_ns(50));
  std::printf("%s", format_report_text(rep).c_str());
}

TEST(RuntimeReplay, OutputIsByteIdenticalAcrossThreadPlacements) {
  const auto a = run_replay(test_config(0, 1, 1), "det-a.pcap");
  const auto b = run_replay(test_config(1, 0, 0), "det-b.pcap");
  const auto c = run_replay(test_config(0, 0, 0), "det-c.pcap");
  ASSERT_GT(a.output.size(), 24u);
  const auto hash = [](const std::vector<uint8_t>& v) { return output::crc32c(v); };
  EXPECT_EQ(hash(a.output), hash(b.output));
  EXPECT_EQ(hash(a.output), hash(c.output));
  EXPECT_EQ(a.output, b.output);
}

TEST(RuntimeReplay, PacedReplayDropsOldestWholeScansWhenBehind) {
  // Input at 5x recorded pace = one scan per 20 ms; a 70 ms stage falls behind by design.
  StageFactory slow = [](const config::Config&) {
    StageList l;
    l.push_back(std::make_unique<test::SlowStage>(std::chrono::milliseconds(70)));
    l.push_back(std::make_unique<test::ProjectStage>());
    return l;
  };
  const auto r = run_replay(test_config(0, 1, 1), "paced.pcap", 5.0, slow);
  ASSERT_TRUE(r.status.finished);
  EXPECT_GT(r.status.scans_dropped_behind, 0u);
  // Every published scan is accounted for: processed or dropped whole; nothing lost, nothing queued.
  EXPECT_EQ(r.status.scans_processed + r.status.scans_dropped_behind, r.status.scans_in);
  EXPECT_EQ(r.status.frames_sent, r.status.scans_processed);
  EXPECT_EQ(r.report.scans_dropped, r.status.scans_dropped_behind + r.status.scans_dropped_no_frame);
  EXPECT_EQ(r.report.stages[0].dropped, r.report.scans_dropped);
}

TEST(RuntimeReplay, ReconfigurationReachesTheStagesBetweenScans) {
  auto* seen = new std::atomic<int>(0);
  StageFactory f = [seen](const config::Config&) {
    StageList l;
    struct Probe final : Stage {
      explicit Probe(std::atomic<int>* s) : s_(s) {}
      [[nodiscard]] std::string_view name() const noexcept override { return "probe"; }
      void process(Frame&) noexcept override {}
      void reconfigure(const config::PerceptionConfig& p) noexcept override {
        s_->store(static_cast<int>(std::lround(p.obstacle_spread_m * 100)));
      }
      std::atomic<int>* s_;
    };
    l.push_back(std::make_unique<Probe>(seen));
    return l;
  };
  RuntimeOptions o;
  o.send_network = false;
  o.lock_memory = false;
  Runtime rt(test_config(0, 1, 1), one_sensor(), f, o);
  rt.start();
  config::PerceptionConfig p;
  p.obstacle_spread_m = 0.42;
  ASSERT_TRUE(rt.reconfigure(p));
  ReplayRequest rq;
  rq.pcap_path = capture().path.string();
  rt.replay(rq);
  rt.wait();
  EXPECT_EQ(rt.reconfigurations_applied(), 1u);
  EXPECT_EQ(seen->load(), 42);
  delete seen;
}

TEST(RuntimeReplay, StopDuringAPacedReplayFlushesAndEnds) {
  RuntimeOptions o;
  o.send_network = false;
  o.lock_memory = false;
  Runtime rt(test_config(0, 1, 1), one_sensor(), project_only(), o);
  rt.start();
  ReplayRequest rq;
  rq.pcap_path = capture().path.string();
  rq.speed = 1.0;  // 1.2 s of capture
  rt.replay(rq);
  const uint64_t p0 = rt.progress();
  while (rt.status().scans_processed < 2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GT(rt.progress(), p0);
  const auto t0 = std::chrono::steady_clock::now();
  rt.request_stop();
  rt.wait();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("stop took %.1f ms\n", ms);
  const auto st = rt.status();
  EXPECT_TRUE(st.finished);
  EXPECT_LT(st.scans_in, static_cast<uint64_t>(kRotations));
  EXPECT_EQ(st.scans_processed + st.scans_dropped_behind, st.scans_in);
}

TEST(RuntimeReplay, PosesCsvBesideTheCaptureIsInterpolated) {
  const auto dir = test::temp_path("with-poses");
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(capture().path, dir / "capture.pcap", std::filesystem::copy_options::overwrite_existing);
  {
    std::ofstream csv(dir / "poses.csv");
    csv << "time_ns,x,y,z,roll,pitch,yaw\n";
    // 10 m/s straight ahead over the whole capture, a pose every 100 ms from 1 s before its start.
    for (int k = 0; k <= 40; ++k) {
      csv << test::kCaptureStartNs - 1'000'000'000 + int64_t{k} * 100'000'000 << "," << -10.0 + k << ",0,0,0,0,0\n";
    }
  }
  const auto out = dir / "out.pcap";
  RuntimeOptions o;
  o.output_pcap = out.string();
  o.send_network = false;
  o.lock_memory = false;
  Runtime rt(test_config(0, 1, 1), one_sensor(), project_only(), o);
  rt.start();
  ReplayRequest rq;
  rq.pcap_path = (dir / "capture.pcap").string();
  rt.replay(rq);
  rt.wait();
  EXPECT_EQ(rt.status().pose_source, PoseSource::kCsv);
  EXPECT_EQ(rt.status().invalid_poses, 0u);
  auto opened = drivers::PcapReader::open(out.string());
  ASSERT_TRUE(opened.ok());
  output::GridReceiver rx;
  drivers::Packet p;
  int frames = 0;
  while (opened.reader->next(p) == drivers::ReadStatus::kPacket) {
    if (rx.accept(p.payload) != output::ReceiveStatus::kFrameComplete) continue;
    const auto& h = rx.frame().header;
    ASSERT_TRUE(h.flags & output::kFlagPoseValid);
    const double expected_x = -10.0 + 10.0 * static_cast<double>(h.scan_time_ns - (test::kCaptureStartNs - 1'000'000'000)) / 1e9;
    EXPECT_NEAR(h.pose_x, expected_x, 1e-6);
    ++frames;
  }
  EXPECT_GT(frames, 0);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
