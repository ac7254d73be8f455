// Bad input for the RoboSense family: every kind is counted, the packet is dropped whole (the sink sees nothing),
// and nothing crashes or writes out of bounds (run under ASan in CI).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_core.h"
#include "drivers/robosense/robosense_layout.h"
#include "test/drivers/common/family_test_support.h"
#include "test/drivers/robosense/decoder_test_support.h"

namespace drivable::drivers {
namespace {

using test_support::Recorder;
using test_support::Scene;
using test_support::rejected;

const SensorModel& model_named(std::string_view id) { return test_support::model_in(robosense_models(), id); }

// A few valid data packets of `id` (single return) and its DIFOP.
std::vector<EncodedPacket> packets_of(std::string_view id, bool dual = false) {
  const SensorModel& m = model_named(id);
  const Scene s = test_support::scene_of_four_packets(m, 0.2);
  auto encoder = make_robosense_encoder(m, m.nominal, dual);
  return s.encode(*encoder, dual, true);
}

// packets_[0] is the DIFOP; expect() decodes at 1 us.
class RoboSenseMalformed : public test_support::FamilyMalformed<RoboSenseCore> {
 protected:
  RoboSenseMalformed() : FamilyMalformed(model_named("rs-helios"), packets_of("rs-helios"), 1'000) {}
};

TEST_F(RoboSenseMalformed, TruncatedAtEveryInterestingLength) {
  for (std::size_t n : {0u, 1u, 4u, 41u, 42u, 100u, 1247u}) {
    expect(std::vector<uint8_t>(good_.begin(), good_.begin() + static_cast<std::ptrdiff_t>(n)),
           PacketError::kTruncated);
  }
  EXPECT_EQ(rejected(core_, PacketError::kTruncated), 7u);
  EXPECT_EQ(core_.counters().data_packets, 0u);
}

TEST_F(RoboSenseMalformed, LongerDatagramIsAnotherModel) {
  auto p = good_;
  p.push_back(0);
  expect(p, PacketError::kWrongModel);
}

TEST_F(RoboSenseMalformed, BadMagic) {
  auto p = good_;
  p[0] = 0x12;
  expect(p, PacketError::kBadMagic);
  expect(packets_[0].payload, PacketError::kBadMagic);  // a DIFOP on the data port
  EXPECT_EQ(rejected(core_, PacketError::kBadMagic), 2u);
}

TEST_F(RoboSenseMalformed, BadBlockFlagInAnyBlock) {
  for (int b : {0, 5, 11}) {
    auto p = good_;
    p[static_cast<std::size_t>(42 + 100 * b + 1)] = 0xDD;
    expect(p, PacketError::kBadBlockFlag);
  }
  EXPECT_EQ(rejected(core_, PacketError::kBadBlockFlag), 3u);
}

TEST_F(RoboSenseMalformed, AzimuthPast360IsRejectedButExactly360MeansZero) {
  auto p = good_;
  rs_put_be16(p.data() + 42 + 100 * 7 + 2, 36001);
  expect(p, PacketError::kBadAzimuth);
  auto q = good_;
  rs_put_be16(q.data() + 42 + 2, 36000);
  rs_put_be16(q.data() + 42 + 100 + 2, 19);
  expect(q, PacketError::kNone);
  ASSERT_FALSE(rec_.groups.empty());
  EXPECT_LT(rec_.groups[0].azimuth_deg, 0.01f);
}

TEST_F(RoboSenseMalformed, PacketsOfOtherModelsOnThePort) {
  expect(packets_of("rs16")[1].payload, PacketError::kWrongModel);     // RS-16 header id
  expect(packets_of("rs-ruby")[1].payload, PacketError::kWrongModel);  // same id, Ruby block layout
  auto bpearl_v4 = packets_of("rs32")[1].payload;
  bpearl_v4[31] = 0x03;
  bpearl_v4[32] = 0x04;
  RoboSenseCore rs32(model_named("rs32"), model_named("rs32").nominal, {});
  EXPECT_EQ(rs32.decode(bpearl_v4, 0, rec_), PacketError::kWrongModel);
  RoboSenseCore ruby(model_named("rs-ruby"), model_named("rs-ruby").nominal, {});
  EXPECT_EQ(ruby.decode(good_, 0, rec_), PacketError::kWrongModel);  // a Helios packet on a Ruby decoder
  EXPECT_EQ(rejected(core_, PacketError::kWrongModel), 2u);
}

TEST_F(RoboSenseMalformed, FarAndNearDistancesAreCountedAndDropped) {
  auto p = good_;
  rs_put_be16(p.data() + 42 + 4, 0xFFFF);   // 163.8 m at 2.5 mm: within 180 m
  p[17] = 0;                                // 5 mm: the same raw value is 327.7 m, past 180 m
  rs_put_be16(p.data() + 42 + 4 + 3, 100);  // 0.5 m: kept
  rs_put_be16(p.data() + 42 + 4 + 6, 40);   // 0.2 m: closer than min_range 0.3 m
  expect(p, PacketError::kNone);
  EXPECT_EQ(core_.counters().out_of_range, 2u);
  for (const Return& r : rec_.returns) {
    EXPECT_LE(r.range_m, model_.max_range_m);
    EXPECT_GE(r.range_m, 0.3f);
  }
}

TEST_F(RoboSenseMalformed, DuplicateAndOutOfOrderPackets) {
  expect(packets_[1].payload, PacketError::kNone);
  expect(packets_[2].payload, PacketError::kNone);
  expect(packets_[2].payload, PacketError::kDuplicate);
  expect(packets_[1].payload, PacketError::kOutOfOrder);
  expect(packets_[3].payload, PacketError::kNone);
  EXPECT_EQ(rejected(core_, PacketError::kDuplicate), 1u);
  EXPECT_EQ(rejected(core_, PacketError::kOutOfOrder), 1u);
  EXPECT_EQ(core_.counters().data_packets, 3u);
}

TEST_F(RoboSenseMalformed, SensorTimeJumpsAndStallsAreCounted) {
  expect(packets_[1].payload, PacketError::kNone);
  auto stalled = packets_[2].payload;
  std::copy(packets_[1].payload.begin() + 20, packets_[1].payload.begin() + 30, stalled.begin() + 20);
  expect(stalled, PacketError::kNone);
  EXPECT_EQ(core_.counters().time_stalls, 1u);
  auto jumped = packets_[3].payload;
  jumped[25] = static_cast<uint8_t>(jumped[25] + 5);  // +5 s
  expect(jumped, PacketError::kNone);
  EXPECT_EQ(core_.counters().time_jumps, 1u);
}

TEST_F(RoboSenseMalformed, RandomGarbageNeverCrashes) {
  test_support::PacketGarbler garbler(12345);
  for (const SensorModel* m : robosense_models()) {
    RoboSenseCore core(*m, m->nominal, {});
    for (int i = 0; i < 200; ++i) {
      auto p = packets_of(m->id)[1].payload;
      garbler.garble(p, 1 + i % 40);
      Recorder r;
      (void)core.decode(p, 0, r);
      (void)core.decode_difop(p);
      ASSERT_NO_FATAL_FAILURE(test_support::expect_plausible_returns(r, *m));
    }
  }
}

TEST(RoboSenseDifop, RejectsBadDifopsAndKeepsTheTable) {
  const SensorModel& m = model_named("rs32");
  RoboSenseCore core(m, m.nominal, {});
  auto difop = packets_of("rs32")[0].payload;
  EXPECT_EQ(core.decode_difop(std::span(difop).first(100)), PacketError::kTruncated);
  auto bad = difop;
  bad[4] = 0;
  EXPECT_EQ(core.decode_difop(bad), PacketError::kBadMagic);
  auto unprogrammed = difop;
  unprogrammed[468 + 3 * 5] = 0xFF;  // sign byte 0xFF: an unprogrammed flash (§3.1)
  EXPECT_EQ(core.decode_difop(unprogrammed), PacketError::kNone);
  EXPECT_TRUE(core.calibration().nominal);
  EXPECT_EQ(core.counters().aux_packets, 1u);
}

TEST(RoboSenseDifop, UpdatesTheAngleTableInEachFormat) {
  for (std::string_view id : {"rs16", "rs32", "rs-helios", "rs-ruby"}) {
    const SensorModel& m = model_named(id);
    Calibration unit = m.nominal;
    for (int k = 0; k < m.lasers; ++k) {
      unit.laser[static_cast<std::size_t>(k)].elevation_deg += (k < 8 && id == "rs16") ? -0.25f : 0.25f;
      if (id != "rs16")
        unit.laser[static_cast<std::size_t>(k)].azimuth_offset_deg = 0.5f - 0.01f * static_cast<float>(k);
    }
    auto encoder = make_robosense_encoder(m, unit, false);
    std::vector<EncodedPacket> aux;
    encoder->aux_packets(0, aux);
    ASSERT_EQ(aux.size(), 1u);
    EXPECT_EQ(aux[0].port, 7788);
    RoboSenseCore core(m, m.nominal, {});
    ASSERT_EQ(core.decode_difop(aux[0].payload), PacketError::kNone);
    EXPECT_FALSE(core.calibration().nominal) << id;
    for (int k = 0; k < m.lasers; ++k) {
      const auto i = static_cast<std::size_t>(k);
      EXPECT_NEAR(core.calibration().laser[i].elevation_deg, unit.laser[i].elevation_deg, 0.0051) << id << " " << k;
      EXPECT_NEAR(core.calibration().laser[i].azimuth_offset_deg, unit.laser[i].azimuth_offset_deg, 0.0051);
    }
  }
}

TEST(RoboSenseDifop, AFileCalibrationIsNotReplacedByTheDifop) {
  const SensorModel& m = model_named("rs-helios");
  Calibration from_file = m.nominal;
  from_file.nominal = false;
  from_file.source = "/etc/drivable/angle.csv";
  from_file.laser[0].elevation_deg = 20.0f;
  RoboSenseCore core(m, from_file, {});
  ASSERT_EQ(core.decode_difop(packets_of("rs-helios")[0].payload), PacketError::kNone);
  EXPECT_EQ(core.calibration().laser[0].elevation_deg, 20.0f);
  EXPECT_EQ(core.calibration().source, "/etc/drivable/angle.csv");
}

TEST(RoboSenseCalibration, HostileValuesAreClampedNotTrusted) {
  const SensorModel& m = model_named("rs32");
  Calibration bad = m.nominal;
  bad.laser[0].azimuth_offset_deg = -7000.0f;
  bad.laser[1].azimuth_offset_deg = std::numeric_limits<float>::quiet_NaN();
  bad.laser[2].firing_offset_us = 1e12f;
  bad.laser[3].elevation_deg = std::numeric_limits<float>::infinity();
  RoboSenseCore core(m, bad, {});
  Recorder rec;
  ASSERT_EQ(core.decode(packets_of("rs32")[1].payload, 0, rec), PacketError::kNone);
  ASSERT_FALSE(rec.returns.empty());
  for (const Return& r : rec.returns) {
    EXPECT_GE(r.azimuth_deg, 0.0f);
    EXPECT_LT(r.azimuth_deg, 360.0f);
    EXPECT_TRUE(std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.z));
  }
  EXPECT_EQ(core.calibration().laser[0].azimuth_offset_deg, -180.0f);
  EXPECT_EQ(core.calibration().laser[1].azimuth_offset_deg, 0.0f);
}

TEST(RoboSenseTime, HostPolicyPutsTheFirstGroupOnePacketBeforeArrival) {
  const SensorModel& m = model_named("rs32");
  RoboSenseCore core(m, m.nominal, {});  // sensor_time = false
  Recorder rec;
  const int64_t arrival = 5'000'000'000;
  ASSERT_EQ(core.decode(packets_of("rs32")[1].payload, arrival, rec), PacketError::kNone);
  ASSERT_EQ(rec.groups.size(), 12u);
  EXPECT_EQ(rec.groups[0].time_ns, arrival - 12 * 55'520);
  EXPECT_EQ(rec.groups[11].time_ns, arrival - 55'520);
}

TEST(RoboSenseTime, CalendarHeaderIsReadAsUtc) {
  const RsLayout& l = robosense_layout(RsVariant::kRs16);
  std::vector<uint8_t> p(1248, 0);
  // 2023-08-03 11:02:46.123456 UTC = 1691060566 s (date of the Helios capture's bag name).
  const uint8_t stamp[10] = {23, 8, 3, 11, 2, 46, 0, 123, 1, 200};
  std::copy(stamp, stamp + 10, p.begin() + 20);
  int64_t t = 0;
  ASSERT_TRUE(rs_header_time(l, p.data(), t));
  EXPECT_EQ(t, 1'691'060'566'123'456'000);
  p[21] = 13;  // month 13
  EXPECT_FALSE(rs_header_time(l, p.data(), t));
  // Seconds + us form with 48-bit seconds beyond what int64 ns can hold (found by the fuzzer): rejected.
  const RsLayout& helios = robosense_layout(RsVariant::kHelios);
  std::fill(p.begin() + 20, p.begin() + 26, uint8_t{0x80});
  EXPECT_FALSE(rs_header_time(helios, p.data(), t));
}

}  // namespace
}  // namespace drivable::drivers
