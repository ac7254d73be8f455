// PcapWriter: the bytes on disk are checked by hand against the classic pcap layout, RFC 791 (IPv4 header) and
// RFC 768 (UDP), with a checksum verifier written here (a valid header sums to 0xFFFF), and a known example.
#include <gtest/gtest.h>

#include <cstring>
#include <system_error>

#include "drivers/common/pcap_reader.h"
#include "drivers/common/pcap_writer.h"
#include "test/drivers/io/io_test_frames.h"

namespace drivable::drivers {
namespace {

using test::io::Bytes;
using test::io::TempFile;

uint16_t rd16(const Bytes& b, std::size_t at) { return static_cast<uint16_t>((b[at] << 8) | b[at + 1]); }
uint32_t rd_le32(const Bytes& b, std::size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, &b[at], 4);
  return v;
}

// The folded 16-bit one's-complement sum; a correct checksum makes the sum over the covered bytes 0xFFFF.
uint16_t ones_sum(const Bytes& b, std::size_t begin, std::size_t end, uint64_t sum = 0) {
  for (std::size_t i = begin; i < end; i += 2) {
    sum += static_cast<uint64_t>(b[i]) << 8;
    if (i + 1 < end) sum += b[i + 1];
  }
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  return static_cast<uint16_t>(sum);
}

Packet udp(uint32_t dst, const Bytes& payload, int64_t t = 1'700'000'000'123'456'789LL) {
  Packet p;
  p.payload = payload;
  p.time_ns = t;
  p.src_ip = ipv4(192, 168, 1, 201);
  p.dst_ip = dst;
  p.src_port = 2368;
  p.dst_port = 2368;
  return p;
}

TEST(InternetChecksum, MatchesTheTextbookIpv4Example) {
  // The worked example of the IPv4 header checksum (Wikipedia "Internet checksum"/RFC 1071 style): 0xB861.
  const uint8_t header[20] = {0x45, 0x00, 0x00, 0x73, 0x00, 0x00, 0x40, 0x00, 0x40, 0x11,
                              0x00, 0x00, 0xC0, 0xA8, 0x00, 0x01, 0xC0, 0xA8, 0x00, 0xC7};
  EXPECT_EQ(ipv4_header_checksum(header), 0xB861);
}

class PcapWriterLayout : public ::testing::TestWithParam<std::size_t> {};

TEST_P(PcapWriterLayout, HeadersLengthsAndChecksumsAreValid) {
  const std::size_t n = GetParam();
  TempFile file("writer-layout.pcap");
  const Bytes payload = test::io::payload_bytes(n, 42);
  {
    PcapWriter w(file.str());
    ASSERT_TRUE(w.write_udp(udp(ipv4(192, 168, 1, 77), payload)));
    EXPECT_EQ(w.counters().records, 1u);
  }
  const Bytes b = file.read();
  ASSERT_EQ(b.size(), 24 + 16 + 42 + n);
  EXPECT_EQ(rd_le32(b, 0), 0xA1B23C4Du);  // nanosecond magic, host (little-endian) order
  EXPECT_EQ(b[4], 2);                     // version 2.4
  EXPECT_EQ(b[6], 4);
  EXPECT_EQ(rd_le32(b, 16), 65535u);      // snap length
  EXPECT_EQ(rd_le32(b, 20), 1u);          // LINKTYPE_ETHERNET
  EXPECT_EQ(rd_le32(b, 24), 1'700'000'000u);
  EXPECT_EQ(rd_le32(b, 28), 123'456'789u);
  EXPECT_EQ(rd_le32(b, 32), 42 + n);      // incl_len
  EXPECT_EQ(rd_le32(b, 36), 42 + n);      // orig_len
  const std::size_t eth = 40, ip = eth + 14, u = ip + 20;
  EXPECT_EQ(rd16(b, eth + 12), 0x0800);
  EXPECT_EQ(b[ip], 0x45);
  EXPECT_EQ(rd16(b, ip + 2), 28 + n);
  EXPECT_EQ(b[ip + 9], 17);
  EXPECT_EQ(ones_sum(b, ip, ip + 20), 0xFFFF) << "IPv4 header checksum";
  EXPECT_EQ(rd16(b, u + 4), 8 + n);
  // UDP checksum over the pseudo-header (addresses, protocol, length), the UDP header and the payload.
  uint64_t pseudo = rd16(b, ip + 12) + rd16(b, ip + 14) + rd16(b, ip + 16) + rd16(b, ip + 18) + 17 + (8 + n);
  EXPECT_NE(rd16(b, u + 6), 0);
  EXPECT_EQ(ones_sum(b, u, u + 8 + n, pseudo), 0xFFFF) << "UDP checksum";
  EXPECT_EQ(Bytes(b.begin() + static_cast<long>(u + 8), b.end()), payload);
}

// Odd and even sizes, a minimal and the Velodyne/RoboSense sizes.
INSTANTIATE_TEST_SUITE_P(Sizes, PcapWriterLayout, ::testing::Values(0, 1, 511, 1206, 1248));

TEST(PcapWriter, DestinationMacFollowsBroadcastAndMulticast) {
  const Bytes payload(8, 1);
  struct Case {
    uint32_t dst;
    MacAddress mac;
  };
  const PcapWriterOptions defaults;
  for (const Case& c : {Case{ipv4(255, 255, 255, 255), {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
                        Case{ipv4(192, 168, 3, 255), {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
                        Case{ipv4(239, 129, 2, 3), {0x01, 0x00, 0x5E, 0x01, 0x02, 0x03}},  // RFC 1112: low 23 bits
                        Case{ipv4(10, 0, 0, 7), defaults.dst_mac}}) {
    TempFile file("writer-mac.pcap");
    {
      PcapWriter w(file.str());
      ASSERT_TRUE(w.write_udp(udp(c.dst, payload)));
    }
    const Bytes b = file.read();
    EXPECT_EQ(Bytes(b.begin() + 40, b.begin() + 46), Bytes(c.mac.begin(), c.mac.end())) << std::hex << c.dst;
  }
}

TEST(PcapWriter, MicrosecondFilesStoreMicroseconds) {
  TempFile file("writer-micro.pcap");
  {
    PcapWriterOptions o;
    o.resolution = PcapTimeResolution::kMicro;
    PcapWriter w(file.str(), o);
    ASSERT_TRUE(w.write_udp(udp(ipv4(10, 0, 0, 1), Bytes(4, 0), 12'999'999'999LL)));
  }
  const Bytes b = file.read();
  EXPECT_EQ(rd_le32(b, 0), 0xA1B2C3D4u);
  EXPECT_EQ(rd_le32(b, 24), 12u);
  EXPECT_EQ(rd_le32(b, 28), 999'999u);
}

TEST(PcapWriter, RejectsOversizePayloadsAndUdpOnOtherLinkTypes) {
  TempFile file("writer-reject.pcap");
  PcapWriter w(file.str());
  const Bytes big(kMaxUdpPayloadBytes + 1, 0);
  EXPECT_FALSE(w.write_udp(udp(ipv4(10, 0, 0, 1), big)));
  const Bytes max(kMaxUdpPayloadBytes, 0);
  EXPECT_TRUE(w.write_udp(udp(ipv4(10, 0, 0, 1), max)));
  EXPECT_EQ(w.counters().rejected, 1u);
  EXPECT_EQ(w.counters().records, 1u);

  TempFile raw("writer-raw.pcap");
  PcapWriterOptions o;
  o.link_type = kLinktypeRaw;
  PcapWriter wr(raw.str(), o);
  EXPECT_FALSE(wr.write_udp(udp(ipv4(10, 0, 0, 1), Bytes(4, 0))));
  EXPECT_EQ(wr.counters().rejected, 1u);
}

TEST(PcapWriter, SnapLengthCutsFramesAndTheReaderCountsThemTruncated) {
  TempFile file("writer-snap.pcap");
  {
    PcapWriterOptions o;
    o.snap_length = 100;
    PcapWriter w(file.str(), o);
    ASSERT_TRUE(w.write_udp(udp(ipv4(10, 0, 0, 1), Bytes(1206, 3))));
    ASSERT_TRUE(w.write_udp(udp(ipv4(10, 0, 0, 1), Bytes(20, 3))));
  }
  const Bytes b = file.read();
  EXPECT_EQ(rd_le32(b, 32), 100u);
  EXPECT_EQ(rd_le32(b, 36), 42u + 1206u);
  auto r = PcapReader::open(file.str());
  ASSERT_TRUE(r.ok()) << r.error;
  Packet p;
  ASSERT_EQ(r.reader->next(p), ReadStatus::kPacket);
  EXPECT_EQ(p.payload.size(), 20u);
  EXPECT_EQ(r.reader->next(p), ReadStatus::kEnd);
  EXPECT_EQ(r.reader->counters().skipped_of(FrameKind::kTruncated), 1u);
}

TEST(PcapWriter, WritesAfterCloseFailAndCount) {
  TempFile file("writer-closed.pcap");
  PcapWriter w(file.str());
  EXPECT_TRUE(w.close());
  EXPECT_FALSE(w.write_udp(udp(ipv4(10, 0, 0, 1), Bytes(4, 0))));
  EXPECT_EQ(w.counters().write_errors, 1u);
  EXPECT_FALSE(w.close());
}

TEST(PcapWriter, UnwritablePathThrows) {
  EXPECT_THROW(PcapWriter("/nonexistent/drivable/out.pcap"), std::system_error);
}

}  // namespace
}  // namespace drivable::drivers
