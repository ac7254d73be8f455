// Bad input, DIFOP handling and time for the Leishen family: every kind counted, rejected packets leave the sink
// untouched, nothing crashes.
#include <gtest/gtest.h>

#include <string>

#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_core.h"
#include "drivers/leishen/leishen_layout.h"
#include "test/drivers/common/family_test_support.h"
#include "test/drivers/robosense/decoder_test_support.h"

namespace drivable::drivers {
namespace {

using test_support::Recorder;
using test_support::Scene;
using test_support::rejected;

const SensorModel& model_named(std::string_view id) { return test_support::model_in(leishen_models(), id); }

std::vector<EncodedPacket> packets_of(std::string_view id, bool dual = false, const Calibration* cal = nullptr) {
  const SensorModel& m = model_named(id);
  const Scene s = test_support::scene_of_four_packets(m, 0.18);
  auto encoder = make_leishen_encoder(m, cal ? *cal : m.nominal, dual);
  return s.encode(*encoder, dual, true);
}

class LeishenMalformed : public test_support::FamilyMalformed<LeishenCore> {
 protected:
  LeishenMalformed() : FamilyMalformed(model_named("c32-v4"), packets_of("c32-v4"), 1'000'000'000) {}
};

TEST_F(LeishenMalformed, Truncated) {
  for (std::size_t n : {0u, 3u, 99u, 1200u, 1205u, 1211u}) {
    expect(std::vector<uint8_t>(good_.begin(), good_.begin() + static_cast<std::ptrdiff_t>(n)),
           PacketError::kTruncated);
  }
  EXPECT_EQ(rejected(core_, PacketError::kTruncated), 6u);
}

TEST_F(LeishenMalformed, OtherGenerationsAndModelsAreWrongModel) {
  expect(packets_of("c32-v3")[1].payload, PacketError::kWrongModel);  // 1206-byte V3.0 packet
  expect(packets_of("c16-v4")[1].payload, PacketError::kWrongModel);  // model byte 0x10
  auto longer = good_;
  longer.push_back(0);
  expect(longer, PacketError::kWrongModel);
  LeishenCore v3(model_named("c32-v3"), model_named("c32-v3").nominal, {});
  EXPECT_EQ(v3.decode(good_, 0, rec_), PacketError::kWrongModel);  // 1212 bytes on a V3.0 decoder
  EXPECT_EQ(rejected(core_, PacketError::kWrongModel), 3u);
}

TEST_F(LeishenMalformed, C32wRelativesDecodeButAreCounted) {
  auto p = packets_of("c32w")[1].payload;
  LeishenCore c32w(model_named("c32w"), model_named("c32w").nominal, {});
  p[1211] = 0x47;  // C32WN: same layout, another table
  EXPECT_EQ(c32w.decode(p, 0, rec_), PacketError::kNone);
  EXPECT_EQ(c32w.counters().model_byte_mismatch, 1u);
  p[1211] = 0x20;
  EXPECT_EQ(c32w.decode(p, 0, rec_), PacketError::kWrongModel);
}

TEST_F(LeishenMalformed, BadBlockFlagAndAzimuth) {
  auto p = good_;
  p[100 * 6] = 0x00;
  expect(p, PacketError::kBadBlockFlag);
  auto q = good_;
  ls_put_le16(q.data() + 100 * 11 + 2, 40000);
  expect(q, PacketError::kBadAzimuth);
}

TEST_F(LeishenMalformed, FarDistancesCounted) {
  auto p = good_;
  ls_put_le16(p.data() + 4, 0xFFFF);  // 262 m at 4 mm: past 200 m
  ls_put_le16(p.data() + 7, 50);      // 0.2 m: closer than 0.3 m
  expect(p, PacketError::kNone);
  EXPECT_EQ(core_.counters().out_of_range, 2u);
}

TEST_F(LeishenMalformed, DuplicateAndOutOfOrder) {
  expect(packets_[1].payload, PacketError::kNone);
  expect(packets_[2].payload, PacketError::kNone);
  expect(packets_[2].payload, PacketError::kDuplicate);
  expect(packets_[1].payload, PacketError::kOutOfOrder);
  expect(packets_[3].payload, PacketError::kNone);
  EXPECT_EQ(core_.counters().data_packets, 3u);
}

TEST_F(LeishenMalformed, RandomGarbageNeverCrashes) {
  test_support::PacketGarbler garbler(777);
  for (const SensorModel* m : leishen_models()) {
    LeishenCore core(*m, m->nominal, {});
    const auto base = packets_of(m->id);
    for (int i = 0; i < 200; ++i) {
      auto p = base[1 + i % 3].payload;
      garbler.garble(p, 1 + i % 40);
      Recorder r;
      (void)core.decode(p, 0, r);
      (void)core.decode_difop(p, 0);
      auto d = base[0].payload;
      garbler.garble(d, 1);
      (void)core.decode_difop(d, 0);
      ASSERT_NO_FATAL_FAILURE(test_support::expect_plausible_returns(r, *m));
    }
  }
}

TEST(LeishenDifop, V3AnglesAreUsedWithinToleranceOfTheNominalTable) {
  for (std::string_view id : {"c16-v3", "c32-v3"}) {
    const SensorModel& m = model_named(id);
    Calibration unit = m.nominal;
    for (int k = 0; k < m.lasers; ++k)
      unit.laser[static_cast<std::size_t>(k)].elevation_deg += 0.01f * static_cast<float>(k);
    LeishenCore core(m, m.nominal, {});
    ASSERT_EQ(core.decode_difop(packets_of(id, false, &unit)[0].payload, 0), PacketError::kNone);
    EXPECT_FALSE(core.calibration().nominal);
    for (int k = 0; k < m.lasers; ++k) {
      const auto i = static_cast<std::size_t>(k);
      EXPECT_NEAR(core.calibration().laser[i].elevation_deg, unit.laser[i].elevation_deg, 0.006) << id << " " << k;
    }
    // One angle 4 deg off: the vendor rule keeps the nominal table.
    Calibration wild = m.nominal;
    wild.laser[3].elevation_deg += 4.0f;
    LeishenCore strict(m, m.nominal, {});
    ASSERT_EQ(strict.decode_difop(packets_of(id, false, &wild)[0].payload, 0), PacketError::kNone);
    EXPECT_TRUE(strict.calibration().nominal);
    EXPECT_EQ(strict.calibration().laser[3].elevation_deg, m.nominal.laser[3].elevation_deg);
  }
}

TEST(LeishenDifop, BadDifops) {
  LeishenCore core(model_named("c16-v4"), model_named("c16-v4").nominal, {});
  auto d = packets_of("c16-v4")[0].payload;
  EXPECT_EQ(core.decode_difop(std::span(d).first(500), 0), PacketError::kTruncated);
  d[3] = 0x00;
  EXPECT_EQ(core.decode_difop(d, 0), PacketError::kBadMagic);
  EXPECT_EQ(core.counters().aux_packets, 0u);
}

TEST(LeishenTime, V4DateAndNanosecondsAndPtpSeconds) {
  const LsLayout& l = leishen_layout(LsVariant::kC16V4);
  std::vector<uint8_t> p(1212, 0);
  const uint8_t date[6] = {24, 2, 29, 23, 59, 58};  // 2024-02-29 23:59:58 UTC = 1709251198 s
  std::copy(date, date + 6, p.begin() + 1200);
  ls_put_le32(p.data() + 1206, 123'456'789);
  int64_t t = 0;
  ASSERT_TRUE(ls_trailer_time(l, p.data(), LsSubsecond::kNanoseconds, 0, t));
  EXPECT_EQ(t, 1'709'251'198'123'456'789);
  ls_put_le32(p.data() + 1206, 123'456);
  ASSERT_TRUE(ls_trailer_time(l, p.data(), LsSubsecond::kMicroseconds, 0, t));
  EXPECT_EQ(t, 1'709'251'198'123'456'000);
  // PTP: 0xFF then 40-bit big-endian seconds.
  const uint8_t ptp[6] = {0xFF, 0x00, 0x65, 0x5A, 0x3C, 0x10};
  std::copy(ptp, ptp + 6, p.begin() + 1200);
  ASSERT_TRUE(ls_trailer_time(l, p.data(), LsSubsecond::kMicroseconds, 0, t));
  EXPECT_EQ(t, 0x655A3C10LL * 1'000'000'000 + 123'456'000);
}

TEST(LeishenTime, V3MicrosecondsTakeTheSecondFromTheReference) {
  const LsLayout& l = leishen_layout(LsVariant::kC16V3);
  std::vector<uint8_t> p(1206, 0);
  ls_put_le32(p.data() + 1200, 999'900);  // 0.9999 s into a second
  int64_t t = 0;
  // Reference just after a second boundary: the packet belongs to the second before.
  ASSERT_TRUE(ls_trailer_time(l, p.data(), LsSubsecond::kMicroseconds, 1'000'000'050'000'000, t));
  EXPECT_EQ(t, 999'999'999'900'000);
  ASSERT_TRUE(ls_trailer_time(l, p.data(), LsSubsecond::kMicroseconds, 1'000'000'900'000'000, t));
  EXPECT_EQ(t, 1'000'000'999'900'000);
  ls_put_le32(p.data() + 1200, 1'000'000);
  EXPECT_FALSE(ls_trailer_time(l, p.data(), LsSubsecond::kMicroseconds, 0, t));
}

TEST(LeishenTime, V3SensorTimeFollowsTheSecondRollover) {
  const SensorModel& m = model_named("c16-v3");
  DecoderOptions options;
  options.sensor_time = true;
  LeishenCore core(m, m.nominal, options);
  const auto packets = packets_of("c16-v3");
  Recorder rec;
  // DIFOP date says second S; packets arrive with sub-seconds 0.9995 and then 0.0002 (next second).
  ASSERT_EQ(core.decode_difop(packets[0].payload, 0), PacketError::kNone);
  const int64_t s = packets[0].time_ns / 1'000'000'000 * 1'000'000'000;
  auto a = packets[1].payload;
  ls_put_le32(a.data() + 1200, 999'500);
  auto b = packets[2].payload;
  ls_put_le32(b.data() + 1200, 200);
  ASSERT_EQ(core.decode(a, 400'000'000, rec), PacketError::kNone);
  ASSERT_EQ(core.decode(b, 401'000'000, rec), PacketError::kNone);
  ASSERT_EQ(rec.groups.size(), 48u);
  EXPECT_EQ(rec.groups[0].time_ns, s + 999'500'000);
  EXPECT_EQ(rec.groups[24].time_ns, s + 1'000'000'000 + 200'000);
  EXPECT_EQ(core.counters().time_jumps, 0u);
}

}  // namespace
}  // namespace drivable::drivers
