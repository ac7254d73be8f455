// The real RS-Helios capture (32 beams, published as a 16P; see shared/data/real/MANIFEST.md): decoded as
// rs-helios with the angle table from its own DIFOP. Reference facts from the spec §3.4 and the manifest.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_core.h"
#include "test/drivers/robosense/decoder_test_support.h"
#include "test/support/test_paths.h"

namespace drivable::drivers {
namespace {

using test_support::CapturedDatagram;
using test_support::FramePool;
using test_support::Recorder;

constexpr const char* kCapture = "robosense-helios/nebula__helios_rosbag2_2023_08_03-11_02_46.DERIVED.pcap";

const SensorModel& helios() {
  for (const SensorModel* m : robosense_models()) {
    if (m->id == "rs-helios") return *m;
  }
  throw std::runtime_error("rs-helios missing");
}

const CapturedDatagram* find_difop(const std::vector<CapturedDatagram>& all) {
  for (const auto& d : all) {
    if (d.dst_port == 7788) return &d;
  }
  return nullptr;
}

TEST(RoboSenseHeliosCapture, DifopAnglesRotationsRowsAndFloor) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, kCapture);
  const auto datagrams = test_support::read_udp_capture(path);
  ASSERT_EQ(datagrams.size(), 751u);  // MANIFEST: 750 MSOP + 1 DIFOP
  const SensorModel& m = helios();

  auto decoder = make_robosense_decoder(m, m.nominal, {});
  const CapturedDatagram* difop = find_difop(datagrams);
  ASSERT_NE(difop, nullptr);
  ASSERT_EQ(decoder->decode_aux(difop->payload, difop->time_ns), PacketError::kNone);
  const Calibration& cal = decoder->calibration();
  EXPECT_FALSE(cal.nominal);
  EXPECT_EQ(cal.source, "difop");
  EXPECT_EQ(cal.lasers, 32);
  // Spec §3.4: 32 distinct programmed angles, +14.94 ... -53.7 deg; DIFOP return mode strongest (MANIFEST).
  std::set<float> distinct;
  for (int k = 0; k < 32; ++k) distinct.insert(cal.laser[static_cast<std::size_t>(k)].elevation_deg);
  EXPECT_EQ(distinct.size(), 32u);
  EXPECT_NEAR(*distinct.rbegin(), 14.94f, 1e-4);
  EXPECT_NEAR(*distinct.begin(), -53.70f, 1e-4);
  EXPECT_NEAR(cal.laser[0].elevation_deg, 14.94f, 1e-4);

  const ImageGeometry geometry = make_geometry(cal, m.columns_at(600.0), 1);
  FramePool pool(geometry, 8);
  AssemblerOptions ao;
  ao.groups_per_packet = m.groups_per_packet;
  ScanAssembler assembler(geometry, ao, pool);
  int64_t last = 0;
  for (const auto& d : datagrams) {
    if (d.dst_port != 6699) continue;
    ASSERT_EQ(decoder->decode(d.payload, d.time_ns, assembler), PacketError::kNone);
    last = d.time_ns;
  }
  assembler.flush(last);
  EXPECT_EQ(decoder->counters().data_packets, 750u);
  EXPECT_EQ(decoder->counters().model_byte_mismatch, 0u);
  EXPECT_EQ(decoder->return_mode(), ReturnMode::kStrongest);

  int complete = 0;
  for (const Scan& s : pool.published) {
    if (!s.complete) continue;
    ++complete;
    // Rows by ascending elevation: the DIFOP table sorted.
    std::vector<float> sorted(distinct.begin(), distinct.end());
    for (int row = 0; row < 32; ++row) {
      EXPECT_FLOAT_EQ(s.image.row_elevation_deg[static_cast<std::size_t>(row)], sorted[static_cast<std::size_t>(row)]);
    }
    // Plausible fill of a close-range bench scene: nebula's decode of the capture's first (partial) rotation,
    // 1777 blocks, holds 15258 points (spec §3.4), about 27 % of the 56 864 records.
    EXPECT_GT(s.points, 12'000u);
    EXPECT_LT(s.points, 25'000u);
    EXPECT_GT(s.coverage(), 0.97);

    // The five steepest beams (-43 ... -54 deg) see one floor at z = -0.66 ... -0.69 m (spec §3.4); the bench
    // scene puts other things in front of them too, so the floor is their lowest dense level: the 10th percentile
    // of z lies on it and at least 15 % of each beam's returns do.
    for (int row = 0; row < 5; ++row) {
      std::vector<float> z;
      for (int col = 0; col < s.image.cols; ++col) {
        const int i = s.image.index(0, row, col);
        if (s.image.has_return(i)) z.push_back(s.image.z[static_cast<std::size_t>(i)]);
      }
      ASSERT_GT(z.size(), 300u) << "row " << row;
      std::sort(z.begin(), z.end());
      const float p10 = z[z.size() / 10];
      EXPECT_GT(p10, -0.72f) << "row " << row;
      EXPECT_LT(p10, -0.63f) << "row " << row;
      const auto on_floor = std::count_if(z.begin(), z.end(), [](float v) { return v > -0.72f && v < -0.63f; });
      EXPECT_GT(static_cast<double>(on_floor), 0.15 * static_cast<double>(z.size())) << "row " << row;
    }
  }
  EXPECT_EQ(complete, 4);  // MANIFEST: 4 full rotations
}

TEST(RoboSenseHeliosCapture, FirstPartialRotationHasNebulasPointCount) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, kCapture);
  const auto datagrams = test_support::read_udp_capture(path);
  const SensorModel& m = helios();
  DecoderOptions options;
  options.min_range_m = 0.2001f;  // nebula keeps d > 0.2 m (spec §3.4)
  RoboSenseCore core(m, m.nominal, options);
  const CapturedDatagram* difop = find_difop(datagrams);
  ASSERT_NE(difop, nullptr);
  ASSERT_EQ(core.decode_difop(difop->payload), PacketError::kNone);
  // Blocks 0-1776 of the MSOP stream: 148 whole packets and block 0 of the next (spec §3.4: 15258 points).
  Recorder rec;
  int packets = 0;
  for (const auto& d : datagrams) {
    if (d.dst_port != 6699) continue;
    if (packets == 148) {
      auto last = d.payload;
      for (int b = 1; b < 12; ++b) {
        for (int k = 0; k < 32; ++k) rs_put_be16(last.data() + 42 + 100 * b + 4 + 3 * k, 0);
      }
      ASSERT_EQ(core.decode(last, d.time_ns, rec), PacketError::kNone);
      break;
    }
    ASSERT_EQ(core.decode(d.payload, d.time_ns, rec), PacketError::kNone);
    ++packets;
  }
  EXPECT_EQ(rec.returns.size(), 15258u);
}

}  // namespace
}  // namespace drivable::drivers
