// Bad input on the Velodyne data port: each kind is counted and the packet dropped (or the return dropped),
// never a crash, an out-of-bounds write, or a rotation split or merged. Packets are made by the encoder and
// then damaged byte by byte.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "drivers/registry/registry.h"
#include "drivers/velodyne/velodyne.h"
#include "drivers/velodyne/velodyne_models.h"
#include "test/drivers/common/pool_sink.h"

namespace drivable::drivers {
namespace {

std::size_t idx(PacketError e) { return static_cast<std::size_t>(e); }

// `n` consecutive single-return packets of a model at 0.2 deg per group (600 rpm), 10 m everywhere.
std::vector<EncodedPacket> packets_of(const char* id, int n, float start_deg = 0.0f, float range = 10.0f) {
  const SensorModel& m = *find_model(id);
  auto enc = make_velodyne_encoder(m, m.nominal, false);
  std::vector<EncodedPacket> out;
  std::vector<float> r(static_cast<std::size_t>(m.lasers), range);
  std::vector<uint8_t> in(r.size(), 50);
  const auto gns = static_cast<int64_t>(m.group_period_us * 1000.0);
  const float step = m.lasers == 16 ? 0.2f : 0.2f;
  for (int g = 0; g < n * m.groups_per_packet; ++g) {
    GroupReturns gr;
    gr.azimuth_deg = std::fmod(start_deg + static_cast<float>(g) * step, 360.0f);
    gr.time_ns = 1'000'000'000'000LL + g * gns;
    gr.range_m = r;
    gr.intensity = in;
    enc->add_group(gr, out);
  }
  return out;
}

struct Bench {
  explicit Bench(const char* id, DecoderOptions opt = {})
      : model(*find_model(id)),
        geometry(make_geometry(model.nominal, model.columns_at(600), 1)),
        sink(geometry, 8),
        assembler(geometry, {}, sink),
        decoder(make_velodyne_decoder(model, model.nominal, opt)) {}
  PacketError feed(const EncodedPacket& p) { return decoder->decode(p.payload, p.time_ns, assembler); }
  PacketError feed(const std::vector<uint8_t>& bytes, int64_t t = 0) { return decoder->decode(bytes, t, assembler); }
  const SensorModel& model;
  ImageGeometry geometry;
  testing::PoolSink sink;
  ScanAssembler assembler;
  std::unique_ptr<Decoder> decoder;
};

TEST(VelodyneMalformed, TruncatedAndOversizedPackets) {
  Bench b("vlp16");
  const auto p = packets_of("vlp16", 1)[0].payload;
  for (std::size_t n : {0u, 1u, 100u, 1200u, 1205u}) {
    EXPECT_EQ(b.feed(std::vector<uint8_t>(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(n))), PacketError::kTruncated);
  }
  std::vector<uint8_t> longer = p;
  longer.resize(1212);  // a Leishen V4.0 MSOP on the same port
  EXPECT_EQ(b.feed(longer), PacketError::kWrongModel);
  EXPECT_EQ(b.decoder->counters().rejected[idx(PacketError::kTruncated)], 5u);
  EXPECT_EQ(b.decoder->counters().rejected[idx(PacketError::kWrongModel)], 1u);
  EXPECT_EQ(b.decoder->counters().data_packets, 0u);
  EXPECT_EQ(b.assembler.counters().groups, 0u);
}

TEST(VelodyneMalformed, BlockFlagsOfNoModelOrAnotherModel) {
  {
    Bench b("vlp16");
    auto p = packets_of("vlp16", 1)[0].payload;
    p[300] = 0x12;  // block 3 flag no longer FF EE
    EXPECT_EQ(b.feed(p), PacketError::kBadBlockFlag);
  }
  {
    Bench b("vlp16");
    const auto hdl64 = packets_of("hdl64e-s2", 1)[0].payload;  // FF EE / FF DD alternating
    EXPECT_EQ(b.feed(hdl64), PacketError::kWrongModel);
  }
  {
    Bench b("vls128");
    const auto vlp = packets_of("hdl32e", 1)[0].payload;  // single bank: not a VLS-128 packet
    EXPECT_EQ(b.feed(vlp), PacketError::kWrongModel);
  }
  {
    Bench b("hdl64e-s3");
    auto p = packets_of("hdl64e-s3", 1)[0].payload;
    p[101] = 0xEE;  // block 1 should be the lower bank
    EXPECT_EQ(b.feed(p), PacketError::kBadBlockFlag);
    EXPECT_EQ(b.decoder->counters().rejected[idx(PacketError::kBadBlockFlag)], 1u);
  }
}

TEST(VelodyneMalformed, AzimuthPast36000IsRejected36000Accepted) {
  Bench b("hdl32e");
  auto p = packets_of("hdl32e", 1)[0].payload;
  p[702] = 0xA0;  // block 7 azimuth = 36000 (0x8CA0): means 0
  p[703] = 0x8C;
  EXPECT_EQ(b.feed(p), PacketError::kNone);
  auto q = packets_of("hdl32e", 2)[1].payload;
  q[702] = 0xFF;  // 65535
  q[703] = 0xFF;
  EXPECT_EQ(b.feed(q), PacketError::kBadAzimuth);
  EXPECT_EQ(b.decoder->counters().rejected[idx(PacketError::kBadAzimuth)], 1u);
}

TEST(VelodyneMalformed, ModelAndModeBytes) {
  Bench b("vlp16");
  auto ps = packets_of("vlp16", 4);
  ps[0].payload[1205] = 0x10;  // Leishen C16 model byte: not a Velodyne packet
  EXPECT_EQ(b.feed(ps[0]), PacketError::kWrongModel);
  ps[1].payload[1205] = 0x28;  // a VLP-32C id on a VLP-16 stream: warned, decoded
  EXPECT_EQ(b.feed(ps[1]), PacketError::kNone);
  EXPECT_EQ(b.decoder->counters().model_byte_mismatch, 1u);
  ps[2].payload[1204] = 0x3A;  // triple return (VLS-128 extended mode): not supported
  EXPECT_EQ(b.feed(ps[2]), PacketError::kWrongModel);
  ps[3].payload[1204] = 0x38;  // last return
  EXPECT_EQ(b.feed(ps[3]), PacketError::kNone);
  EXPECT_EQ(b.decoder->return_mode(), ReturnMode::kLast);
}

TEST(VelodyneMalformed, DistancesPastTheMaximumAndBelowTheMinimumAreCounted) {
  Bench far("vlp16");
  for (const auto& p : packets_of("vlp16", 3, 0.0f, 120.0f)) EXPECT_EQ(far.feed(p), PacketError::kNone);  // max 100 m
  EXPECT_EQ(far.decoder->counters().points, 0u);
  EXPECT_EQ(far.decoder->counters().out_of_range, 3u * 24u * 16u);
  Bench near("vlp16");
  for (const auto& p : packets_of("vlp16", 3, 0.0f, 0.1f)) EXPECT_EQ(near.feed(p), PacketError::kNone);  // min 0.3 m
  EXPECT_EQ(near.decoder->counters().out_of_range, 3u * 24u * 16u);
}

TEST(VelodyneMalformed, DuplicatesAndOutOfOrderPacketsAreDroppedAndCounted) {
  Bench b("vlp16");
  const auto ps = packets_of("vlp16", 200);
  std::vector<int> order;
  for (int i = 0; i < 200; ++i) order.push_back(i);
  std::swap(order[50], order[51]);  // 51 before 50: 50 is out of order
  order.insert(order.begin() + 100, 99);  // 99 twice in a row
  for (int i : order) (void)b.feed(ps[static_cast<std::size_t>(i)]);
  b.assembler.flush(0);
  EXPECT_EQ(b.decoder->counters().rejected[idx(PacketError::kOutOfOrder)], 1u);
  EXPECT_EQ(b.decoder->counters().rejected[idx(PacketError::kDuplicate)], 1u);
  EXPECT_EQ(b.decoder->counters().data_packets, 199u);
  // 200 packets x 24 groups x 0.2 deg = 960 deg from 0: rotations 0, 1 complete, 2 partial; not split further.
  ASSERT_EQ(b.sink.published.size(), 3u);
  EXPECT_EQ(b.sink.published[1]->gaps, 0u);
  EXPECT_EQ(b.sink.published[0]->gaps, 1u);  // packet 50's columns are missing
}

TEST(VelodyneMalformed, ClockThatRestartsIsFollowedAfterAFewPackets) {
  Bench b("vlp16");
  const auto ps = packets_of("vlp16", 60);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(b.feed(ps[static_cast<std::size_t>(i)]), PacketError::kNone);
  // The stream restarts from packet 10 (azimuth and clock both behind): 7 are refused, then it is followed.
  int refused = 0;
  for (int i = 10; i < 60; ++i) refused += b.feed(ps[static_cast<std::size_t>(i)]) == PacketError::kOutOfOrder;
  EXPECT_EQ(refused, 7);
  EXPECT_GE(b.decoder->counters().time_jumps, 1u);
}

TEST(VelodyneMalformed, SensorTimeJumpsAndStallsAreCounted) {
  Bench b("vlp16");
  auto ps = packets_of("vlp16", 6);
  auto set_toh = [](std::vector<uint8_t>& p, uint32_t v) {
    for (int i = 0; i < 4; ++i) p[1200 + static_cast<std::size_t>(i)] = static_cast<uint8_t>(v >> (8 * i));
  };
  set_toh(ps[0].payload, 1'000'000);
  set_toh(ps[1].payload, 1'001'327);
  set_toh(ps[2].payload, 1'001'327);  // stalled
  set_toh(ps[3].payload, 9'000'000);  // leapt 8 s
  set_toh(ps[4].payload, 9'001'327);
  set_toh(ps[5].payload, 3'700'000'000u);  // not a time past the hour at all
  for (const auto& p : ps) EXPECT_EQ(b.feed(p), PacketError::kNone);
  EXPECT_EQ(b.decoder->counters().time_stalls, 1u);
  EXPECT_EQ(b.decoder->counters().time_jumps, 3u);  // the leap, the leap back from the invalid one, the invalid one
}

TEST(VelodyneMalformed, FovEdgePacketDoesNotInterpolateAcrossTheBlindZone) {
  // A VLP-32C with a limited field of view jumps ~180 deg inside one packet (spec §2.3).
  Bench b("vlp32c");
  auto p = packets_of("vlp32c", 2, 88.0f)[1].payload;
  for (int blk = 8; blk < 12; ++blk) {
    const auto a = static_cast<uint16_t>(27017 + (blk - 8) * 20);
    p[static_cast<std::size_t>(100 * blk + 2)] = static_cast<uint8_t>(a & 0xFF);
    p[static_cast<std::size_t>(100 * blk + 3)] = static_cast<uint8_t>(a >> 8);
  }
  EXPECT_EQ(b.feed(packets_of("vlp32c", 2, 88.0f)[0].payload), PacketError::kNone);
  EXPECT_EQ(b.feed(p), PacketError::kNone);
  b.assembler.flush(0);
  // Every stored return lies within the lasers' offsets (4.2 deg) plus one step of its block azimuth: none of
  // them is smeared into the blind zone between the last block before the jump (91.8 deg) and 270 deg.
  for (const Scan* s : b.sink.published) {
    for (std::size_t i = 0; i < s->image.range_m.size(); ++i) {
      if (s->image.range_m[i] <= 0.0f) continue;
      const float az = s->image.azimuth_deg[i];
      EXPECT_TRUE(az < 97.0f || az > 265.0f) << az;
    }
  }
}

TEST(VelodyneMalformed, RandomBytesNeverCrashAndAreCounted) {
  std::mt19937 rng(7);
  for (const char* id : {"vlp16", "vlp32c", "hdl32e", "hdl64e-s3", "vls128"}) {
    Bench b(id);
    const auto good = packets_of(id, 30);
    uint64_t fed = 0;
    for (int round = 0; round < 300; ++round) {
      std::vector<uint8_t> p = good[static_cast<std::size_t>(round % 30)].payload;
      const int flips = 1 + static_cast<int>(rng() % 40);
      for (int f = 0; f < flips; ++f) p[rng() % p.size()] = static_cast<uint8_t>(rng());
      if (round % 17 == 0) p.resize(rng() % 1300);
      (void)b.feed(p, round);
      ++fed;
    }
    b.assembler.flush(0);
    const auto& c = b.decoder->counters();
    uint64_t rejected = 0;
    for (uint64_t r : c.rejected) rejected += r;
    EXPECT_EQ(c.data_packets + rejected, fed) << id;
  }
}

TEST(VelodyneMalformed, AuxPacketsAreCheckedBySize) {
  Bench b("vlp16");
  std::vector<EncodedPacket> aux;
  make_velodyne_encoder(b.model, b.model.nominal, false)->aux_packets(123'000'000'000, aux);
  ASSERT_EQ(aux.size(), 1u);
  EXPECT_EQ(aux[0].port, 8308);
  EXPECT_EQ(b.decoder->decode_aux(aux[0].payload, 0), PacketError::kNone);
  EXPECT_EQ(b.decoder->decode_aux(std::vector<uint8_t>(100), 0), PacketError::kTruncated);
  EXPECT_EQ(b.decoder->decode_aux(std::vector<uint8_t>(600), 0), PacketError::kWrongModel);
  EXPECT_EQ(b.decoder->counters().aux_packets, 1u);
}

}  // namespace
}  // namespace drivable::drivers
