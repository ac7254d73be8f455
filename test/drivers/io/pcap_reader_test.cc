// PcapReader against the real captures (counts from shared/data/real/MANIFEST.md), against files built here by
// hand or by PcapWriter (every link type, VLAN stacks, pcapng, skipped traffic by kind), and against damaged files
// (truncated mid-header and mid-record, corrupt record headers, garbage), where the error must name the record
// and the byte offset computed here from the file layout.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <map>
#include <utility>

#include "drivers/common/packet.h"
#include "drivers/common/pcap_reader.h"
#include "drivers/common/pcap_writer.h"
#include "test/drivers/io/io_test_frames.h"
#include "test/support/test_paths.h"

namespace drivable::drivers {
namespace {

using test::io::Bytes;
using test::io::TempFile;

constexpr uint32_t kSensorIp = ipv4(192, 168, 1, 201);
constexpr uint32_t kHostIp = ipv4(192, 168, 1, 77);
constexpr std::size_t kFileHeader = 24;    // classic pcap file header
constexpr std::size_t kRecordHeader = 16;  // classic pcap record header

struct Drained {
  std::vector<Packet> meta;         // payload spans are dangling after the read; sizes and addresses only
  std::vector<Bytes> payloads;
  ReadStatus last = ReadStatus::kPacket;
};

Drained drain(PcapReader& r) {
  Drained d;
  Packet p;
  while ((d.last = r.next(p)) == ReadStatus::kPacket) {
    d.meta.push_back(p);
    d.payloads.emplace_back(p.payload.begin(), p.payload.end());
  }
  return d;
}

std::unique_ptr<PcapReader> open_ok(const std::string& path, const PortFilter& ports = {}) {
  auto r = PcapReader::open(path, ports);
  EXPECT_TRUE(r.ok()) << r.error;
  return std::move(r.reader);
}

// ---- real captures -------------------------------------------------------------------------------------------

TEST(PcapReaderReal, MontereyHdl32eRecordsAndPortsMatchManifest) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  auto r = open_ok(path.string());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->format(), CaptureFormat::kPcapMicro);
  std::map<std::pair<uint16_t, std::size_t>, int> by_port_and_size;
  Packet p;
  int other_addresses = 0;
  while (r->next(p) == ReadStatus::kPacket) {
    ++by_port_and_size[{p.dst_port, p.payload.size()}];
    if (p.src_ip != kSensorIp || p.dst_ip != ipv4(255, 255, 255, 255)) ++other_addresses;
  }
  EXPECT_EQ(r->counters().records, 3001u);
  EXPECT_EQ(r->counters().delivered, 3001u);
  EXPECT_EQ((by_port_and_size[{2368, 1206}]), 2702);
  EXPECT_EQ((by_port_and_size[{8308, 512}]), 299);
  EXPECT_EQ(by_port_and_size.size(), 2u);
  EXPECT_EQ(other_addresses, 0);
  EXPECT_EQ(r->next(p), ReadStatus::kEnd);  // stays at the end
}

TEST(PcapReaderReal, PortFilterKeepsOnlyDataPort) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, "velodyne-hdl32e/veloview__monterey-first-100-packets.pcap");
  auto r = open_ok(path.string(), PortFilter{2368});
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  EXPECT_EQ(d.meta.size(), 2702u);
  EXPECT_EQ(r->counters().skipped_of(FrameKind::kOtherPort), 299u);
  // A Velodyne data packet starts with block flag FF EE (spec section 2.1).
  ASSERT_FALSE(d.payloads.empty());
  EXPECT_EQ(d.payloads.front()[0], 0xFF);
  EXPECT_EQ(d.payloads.front()[1], 0xEE);
}

TEST(PcapReaderReal, BtladMixedTrafficSkipsTheArpFrame) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, "velodyne-vlp16/btlad__my.pcap");
  auto r = open_ok(path.string());
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  // The file ends 258 bytes into a 79th record (a 554-byte position frame starting at offset 72426; the file is
  // 72684 bytes): the MANIFEST's 78 records are the complete ones. The reader must say so, not end quietly.
  EXPECT_EQ(d.last, ReadStatus::kError);
  EXPECT_EQ(r->error().record, 79u) << r->error().message;
  EXPECT_EQ(r->error().offset, 72426u) << r->error().message;
  EXPECT_EQ(r->counters().records, 78u);
  EXPECT_EQ(r->counters().skipped_of(FrameKind::kNonIp), 1u);
  int data = 0, position = 0;
  for (const auto& m : d.meta) {
    data += m.dst_port == 2368 && m.payload.size() == 1206;
    position += m.dst_port == 8308 && m.payload.size() == 512;
  }
  EXPECT_EQ(data, 41);
  EXPECT_EQ(position, 36);
}

TEST(PcapReaderReal, MrptHdl32eUnusualAddressing) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, "velodyne-hdl32e/mrpt__sample_velodyne_hdl32.pcap");
  auto r = open_ok(path.string(), PortFilter{2368});
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  ASSERT_EQ(d.meta.size(), 500u);
  for (const auto& m : d.meta) {
    ASSERT_EQ(m.src_ip, ipv4(192, 168, 17, 162));
    ASSERT_EQ(m.src_port, 443);
    ASSERT_EQ(m.dst_ip, ipv4(192, 168, 3, 255));
  }
}

TEST(PcapReaderReal, HeliosMsopAndDifop) {
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, "robosense-helios/nebula__helios_rosbag2_2023_08_03-11_02_46.DERIVED.pcap");
  auto r = open_ok(path.string(), PortFilter{6699, 7788});
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  int msop = 0, difop = 0;
  for (std::size_t i = 0; i < d.meta.size(); ++i) {
    if (d.payloads[i].size() != 1248) continue;
    // MSOP header 55 AA 05 5A, DIFOP header A5 FF 00 5A (spec section 1).
    msop += d.meta[i].dst_port == 6699 && d.payloads[i][0] == 0x55 && d.payloads[i][1] == 0xAA;
    difop += d.meta[i].dst_port == 7788 && d.payloads[i][0] == 0xA5 && d.payloads[i][1] == 0xFF;
  }
  EXPECT_EQ(r->counters().records, 751u);
  EXPECT_EQ(msop, 750);
  EXPECT_EQ(difop, 1);
}

// Every capture of the MANIFEST: records, data datagrams (payload size, destination port) and aux datagrams.
struct ManifestEntry {
  const char* file;
  uint64_t records;
  uint16_t data_port;
  std::size_t data_bytes;
  int data_packets;
  uint16_t aux_port;
  std::size_t aux_bytes;
  int aux_packets;
};

class PcapReaderManifest : public ::testing::TestWithParam<ManifestEntry> {};

TEST_P(PcapReaderManifest, CountsMatch) {
  const ManifestEntry& e = GetParam();
  DRIVABLE_REQUIRE_REAL_CAPTURE(path, e.file);
  auto r = open_ok(path.string());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->link_type(), 1);  // MANIFEST: "link 1" (Ethernet) for every capture
  int data = 0, aux = 0;
  Packet p;
  ReadStatus s;
  while ((s = r->next(p)) == ReadStatus::kPacket) {
    data += p.dst_port == e.data_port && p.payload.size() == e.data_bytes;
    aux += p.dst_port == e.aux_port && p.payload.size() == e.aux_bytes;
  }
  EXPECT_EQ(s, ReadStatus::kEnd) << r->error().message;
  EXPECT_EQ(r->counters().records, e.records);
  EXPECT_EQ(data, e.data_packets);
  EXPECT_EQ(aux, e.aux_packets);
}

INSTANTIATE_TEST_SUITE_P(
    Real, PcapReaderManifest,
    ::testing::Values(
        ManifestEntry{"robosense-helios/nebula__helios_rosbag2_2023_08_03-11_02_46.DERIVED.pcap", 751, 6699, 1248,
                      750, 7788, 1248, 1},
        ManifestEntry{"velodyne-hdl32e/mrpt__sample_velodyne_hdl32.pcap", 500, 2368, 1206, 500, 8308, 512, 0},
        ManifestEntry{"velodyne-hdl32e/rust-lidar-utils__hdl32_example.pcap", 976, 2368, 1206, 876, 8308, 512, 100},
        ManifestEntry{"velodyne-hdl32e/rust-lidar-utils__velodyne_vlp32__actually_HDL-32E.pcap", 100, 2368, 1206, 91,
                      8308, 512, 9},
        ManifestEntry{"velodyne-hdl32e/veloview__monterey-first-100-packets.pcap", 3001, 2368, 1206, 2702, 8308, 512,
                      299},
        ManifestEntry{"velodyne-vlp16/einride__recording.DERIVED.pcap", 1000, 2368, 1206, 1000, 8308, 512, 0},
        ManifestEntry{"velodyne-vlp16/mrpt__sample_velodyne_vlp16_gps.pcap", 350, 2368, 1206, 293, 8308, 512, 57},
        ManifestEntry{"velodyne-vlp16/nebula__vlp16_1673400471837873222.DERIVED.pcap", 603, 2368, 1206, 603, 8308,
                      512, 0},
        ManifestEntry{"velodyne-vlp16/rust-lidar-utils__velodyne_example.pcap", 84, 2368, 1206, 84, 8308, 512, 0},
        ManifestEntry{"velodyne-vlp16/rust-lidar-utils__velodyne_vlp16.pcap", 100, 2368, 1206, 84, 8308, 512, 16},
        ManifestEntry{"velodyne-vlp16/veloview__vlp-16-test-90deg-1-50-frames.pcap", 2269, 2368, 1206, 1902, 8308, 512,
                      367}),
    [](const auto& entry) {
      std::string name = entry.param.file;
      name = name.substr(name.find('/') + 1);
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

// ---- files made here -----------------------------------------------------------------------------------------

Packet meta(uint32_t src, uint32_t dst, uint16_t sport, uint16_t dport, const Bytes& payload, int64_t t) {
  Packet p;
  p.payload = payload;
  p.src_ip = src;
  p.dst_ip = dst;
  p.src_port = sport;
  p.dst_port = dport;
  p.time_ns = t;
  return p;
}

class PcapReaderResolution : public ::testing::TestWithParam<PcapTimeResolution> {};

TEST_P(PcapReaderResolution, WriterFilesReadBackExactly) {
  TempFile file("roundtrip.pcap");
  const PcapTimeResolution res = GetParam();
  std::vector<Bytes> payloads;
  std::vector<int64_t> times;
  {
    PcapWriterOptions o;
    o.resolution = res;
    PcapWriter w(file.str(), o);
    for (int i = 0; i < 20; ++i) {
      payloads.push_back(test::io::payload_bytes(100 + static_cast<std::size_t>(i) * 53, static_cast<uint8_t>(i)));
      times.push_back(1'600'000'000'123'456'789LL + i * 1'327'104LL);
      ASSERT_TRUE(w.write_udp(meta(kSensorIp, kHostIp, static_cast<uint16_t>(2368 + i % 2),
                                   static_cast<uint16_t>(2368 + i % 2), payloads.back(), times.back())));
    }
    ASSERT_TRUE(w.close());
  }
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->format(), res == PcapTimeResolution::kNano ? CaptureFormat::kPcapNano : CaptureFormat::kPcapMicro);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  ASSERT_EQ(d.payloads.size(), payloads.size());
  for (std::size_t i = 0; i < payloads.size(); ++i) {
    EXPECT_EQ(d.payloads[i], payloads[i]) << i;
    const int64_t expect_t = res == PcapTimeResolution::kNano ? times[i] : times[i] / 1000 * 1000;
    EXPECT_EQ(d.meta[i].time_ns, expect_t) << i;
    EXPECT_EQ(d.meta[i].src_ip, kSensorIp);
    EXPECT_EQ(d.meta[i].dst_ip, kHostIp);
    EXPECT_EQ(d.meta[i].dst_port, 2368 + i % 2);
  }
}

INSTANTIATE_TEST_SUITE_P(Both, PcapReaderResolution,
                         ::testing::Values(PcapTimeResolution::kMicro, PcapTimeResolution::kNano));

struct LinkCase {
  const char* name;
  uint32_t link_type;
  Bytes (*frame)(const Bytes& ip);
};

Bytes frame_ethernet(const Bytes& ip) { return test::io::ethernet(0x0800, ip); }
Bytes frame_vlan(const Bytes& ip) { return test::io::ethernet(0x0800, ip, {0x8100}); }
Bytes frame_qinq(const Bytes& ip) { return test::io::ethernet(0x0800, ip, {0x88A8, 0x8100}); }
Bytes frame_qinq_old(const Bytes& ip) { return test::io::ethernet(0x0800, ip, {0x9100, 0x8100}); }
Bytes frame_sll(const Bytes& ip) { return test::io::sll(0x0800, ip); }
Bytes frame_sll_vlan(const Bytes& ip) {
  Bytes tagged;
  test::io::append16(tagged, 7);  // TCI
  test::io::append16(tagged, 0x0800);
  tagged.insert(tagged.end(), ip.begin(), ip.end());
  return test::io::sll(0x8100, tagged);
}
Bytes frame_sll2(const Bytes& ip) { return test::io::sll2(0x0800, ip); }
Bytes frame_raw(const Bytes& ip) { return ip; }

class PcapReaderLinkTypes : public ::testing::TestWithParam<LinkCase> {};

TEST_P(PcapReaderLinkTypes, FindsTheUdpPayload) {
  const LinkCase& c = GetParam();
  TempFile file(std::string("link-") + c.name + ".pcap");
  const Bytes payload = test::io::payload_bytes(1206, 9);
  {
    PcapWriterOptions o;
    o.link_type = c.link_type;
    PcapWriter w(file.str(), o);
    ASSERT_TRUE(w.write_frame(c.frame(test::io::ipv4_udp(kSensorIp, kHostIp, 2368, 2368, payload)), 5'000'000'000));
    ASSERT_TRUE(w.write_frame(c.frame(test::io::ipv4_udp(kSensorIp, kHostIp, 8308, 8308, Bytes(512, 1))),
                              5'000'100'000));
    ASSERT_TRUE(w.close());
  }
  auto r = open_ok(file.str(), PortFilter{2368});
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  ASSERT_EQ(d.payloads.size(), 1u);
  EXPECT_EQ(d.payloads[0], payload);
  EXPECT_EQ(d.meta[0].src_ip, kSensorIp);
  EXPECT_EQ(d.meta[0].time_ns, 5'000'000'000);
  EXPECT_EQ(r->counters().skipped_of(FrameKind::kOtherPort), 1u);
}

INSTANTIATE_TEST_SUITE_P(All, PcapReaderLinkTypes,
                         ::testing::Values(LinkCase{"ethernet", kLinktypeEthernet, frame_ethernet},
                                           LinkCase{"vlan", kLinktypeEthernet, frame_vlan},
                                           LinkCase{"qinq", kLinktypeEthernet, frame_qinq},
                                           LinkCase{"qinq9100", kLinktypeEthernet, frame_qinq_old},
                                           LinkCase{"sll", kLinktypeLinuxSll, frame_sll},
                                           LinkCase{"sllvlan", kLinktypeLinuxSll, frame_sll_vlan},
                                           LinkCase{"sll2", kLinktypeLinuxSll2, frame_sll2},
                                           LinkCase{"raw", kLinktypeRaw, frame_raw}),
                         [](const auto& link_case) { return std::string(link_case.param.name); });

TEST(PcapReader, SkipsAndCountsOtherTrafficByKind) {
  TempFile file("kinds.pcap");
  const Bytes payload = test::io::payload_bytes(64, 3);
  const Bytes udp = test::io::ipv4_udp(kSensorIp, kHostIp, 2368, 2368, payload);
  Bytes malformed_udp = udp;
  malformed_udp.at(20 + 4) = 0;  // UDP length 4 < 8
  malformed_udp.at(20 + 5) = 4;
  Bytes bad_ihl = udp;
  bad_ihl.at(0) = 0x43;  // IHL 3 words
  {
    PcapWriter w(file.str());
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, udp), 1));
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0806, Bytes(28, 0)), 2));                    // ARP
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x86DD, Bytes(48, 0)), 3));                    // IPv6
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, test::io::ipv4_udp(kSensorIp, kHostIp, 1, 2, payload,
                                                                             0x4000, 6)), 4));  // TCP
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, test::io::ipv4_udp(kSensorIp, kHostIp, 2368, 2368,
                                                                             payload, 0x2000)), 5));  // MF
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, test::io::ipv4_udp(kSensorIp, kHostIp, 2368, 2368,
                                                                             payload, 0x00B9)), 6));  // offset
    const Bytes cut = test::io::ethernet(0x0800, udp);
    ASSERT_TRUE(w.write_frame(Bytes(cut.begin(), cut.begin() + 60), 7, static_cast<uint32_t>(cut.size())));
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, malformed_udp), 8));
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, bad_ihl), 9));
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x8100, Bytes(2, 0)), 10));  // VLAN tag cut short
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, udp, {0x8100, 0x8100, 0x8100, 0x8100, 0x8100}), 11));
    ASSERT_TRUE(w.close());
  }
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  ASSERT_EQ(d.payloads.size(), 1u);
  EXPECT_EQ(d.payloads[0], payload);
  const PcapCounters& c = r->counters();
  EXPECT_EQ(c.records, 11u);
  EXPECT_EQ(c.skipped_of(FrameKind::kNonIp), 1u);
  EXPECT_EQ(c.skipped_of(FrameKind::kIpv6), 1u);
  EXPECT_EQ(c.skipped_of(FrameKind::kNonUdp), 1u);
  EXPECT_EQ(c.skipped_of(FrameKind::kIpFragment), 2u);
  EXPECT_EQ(c.skipped_of(FrameKind::kTruncated), 2u);
  EXPECT_EQ(c.skipped_of(FrameKind::kMalformed), 3u);
}

TEST(PcapReader, OverstatedIpLengthIsTrustedOnlyWhenTheUdpLengthFits) {
  // Real VeloView-era captures state an IPv4 total length of 1234 for 512-byte position packets.
  TempFile file("ip-length.pcap");
  const Bytes payload = test::io::payload_bytes(512, 4);
  Bytes liar = test::io::ipv4_udp(kSensorIp, kHostIp, 8308, 8308, payload);
  liar.at(2) = 0x04;  // total length 1234
  liar.at(3) = 0xD2;
  const Bytes full = test::io::ethernet(0x0800, test::io::ipv4_udp(kSensorIp, kHostIp, 8308, 8308, payload));
  {
    PcapWriter w(file.str());
    ASSERT_TRUE(w.write_frame(test::io::ethernet(0x0800, liar), 1));
    // A frame the capture cut: the UDP length does not fit either, so it stays truncated.
    ASSERT_TRUE(w.write_frame(Bytes(full.begin(), full.begin() + 300), 2, static_cast<uint32_t>(full.size())));
  }
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  ASSERT_EQ(d.payloads.size(), 1u);
  EXPECT_EQ(d.payloads[0], payload);
  EXPECT_EQ(r->counters().ip_length_wrong, 1u);
  EXPECT_EQ(r->counters().skipped_of(FrameKind::kTruncated), 1u);
}

TEST(PcapReader, EthernetPaddingIsNotPayload) {
  TempFile file("padding.pcap");
  const Bytes payload = {1, 2, 3, 4};
  Bytes frame = test::io::ethernet(0x0800, test::io::ipv4_udp(kSensorIp, kHostIp, 9, 9, payload));
  frame.resize(60, 0xEE);  // minimum Ethernet frame without FCS
  {
    PcapWriter w(file.str());
    ASSERT_TRUE(w.write_frame(frame, 1));
  }
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  ASSERT_EQ(d.payloads.size(), 1u);
  EXPECT_EQ(d.payloads[0], payload);
}

TEST(PcapReader, TimeRunningBackwardsIsCountedNotFatal) {
  TempFile file("backwards.pcap");
  const Bytes payload(10, 1);
  {
    PcapWriter w(file.str());
    for (int64_t t : {3'000'000'000LL, 2'000'000'000LL, 4'000'000'000LL}) {
      ASSERT_TRUE(w.write_udp(meta(kSensorIp, kHostIp, 1, 2368, payload, t)));
    }
  }
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  EXPECT_EQ(d.meta.size(), 3u);
  EXPECT_EQ(r->counters().time_regressions, 1u);
}

class PcapReaderPcapng : public ::testing::TestWithParam<uint16_t> {};

TEST_P(PcapReaderPcapng, ReadsEnhancedPacketBlocks) {
  const uint16_t link = GetParam();
  test::io::PcapngBuilder b(link);
  std::vector<Bytes> payloads;
  for (int i = 0; i < 5; ++i) {
    payloads.push_back(test::io::payload_bytes(1248, static_cast<uint8_t>(i)));
    const Bytes ip = test::io::ipv4_udp(kSensorIp, kHostIp, 6699, 6699, payloads.back());
    b.packet(link == kLinktypeLinuxSll2 ? test::io::sll2(0x0800, ip) : test::io::ethernet(0x0800, ip),
             1'691'000'000'000'000'001ULL + static_cast<uint64_t>(i) * 1'000'000);
    if (i == 2) b.custom_block();
  }
  TempFile file("ng.pcapng");
  file.write(b.bytes);
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->format(), CaptureFormat::kPcapng);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd) << r->error().message;
  ASSERT_EQ(d.payloads.size(), payloads.size());
  for (std::size_t i = 0; i < payloads.size(); ++i) {
    EXPECT_EQ(d.payloads[i], payloads[i]);
    EXPECT_EQ(d.meta[i].time_ns, 1'691'000'000'000'000'001LL + static_cast<int64_t>(i) * 1'000'000);
  }
}

INSTANTIATE_TEST_SUITE_P(EthernetAndSll2, PcapReaderPcapng,
                         ::testing::Values(uint16_t{kLinktypeEthernet}, uint16_t{kLinktypeLinuxSll2}));

// ---- damaged files -------------------------------------------------------------------------------------------

// Three records of `payload_size` bytes each; returns the file bytes. Record k (1-based) starts at
// 24 + (k-1) * (16 + 42 + payload_size).
Bytes three_record_file(const TempFile& file, std::size_t payload_size,
                        PcapTimeResolution res = PcapTimeResolution::kNano) {
  PcapWriterOptions o;
  o.resolution = res;
  PcapWriter w(file.str(), o);
  for (int i = 0; i < 3; ++i) {
    const Bytes p = test::io::payload_bytes(payload_size, static_cast<uint8_t>(i));
    EXPECT_TRUE(w.write_udp(meta(kSensorIp, kHostIp, 2368, 2368, p, 1'000'000'000LL * (i + 1))));
  }
  EXPECT_TRUE(w.close());
  return file.read();
}

std::size_t record_offset(int k, std::size_t payload_size) {
  return kFileHeader + static_cast<std::size_t>(k - 1) * (kRecordHeader + kEthIpv4UdpHeaderBytes + payload_size);
}

void expect_error_at(const std::string& path, uint64_t record, uint64_t offset, std::size_t delivered_before) {
  auto r = open_ok(path);
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kError);
  EXPECT_EQ(d.meta.size(), delivered_before);
  EXPECT_EQ(r->error().record, record) << r->error().message;
  EXPECT_EQ(r->error().offset, offset) << r->error().message;
  EXPECT_NE(r->error().message.find("record " + std::to_string(record)), std::string::npos) << r->error().message;
  EXPECT_NE(r->error().message.find("offset " + std::to_string(offset)), std::string::npos) << r->error().message;
  Packet p;
  EXPECT_EQ(r->next(p), ReadStatus::kError);  // sticky
}

TEST(PcapReaderDamaged, CutInsideARecordHeader) {
  TempFile file("cut-header.pcap");
  const Bytes full = three_record_file(file, 1206);
  const std::size_t r3 = record_offset(3, 1206);
  ASSERT_EQ(full.size(), record_offset(4, 1206));  // the layout assumed above
  file.write(full, r3 + 7);
  expect_error_at(file.str(), 3, r3, 2);
}

TEST(PcapReaderDamaged, CutInsideRecordData) {
  TempFile file("cut-data.pcap");
  const Bytes full = three_record_file(file, 1206);
  const std::size_t r2 = record_offset(2, 1206);
  file.write(full, r2 + kRecordHeader + 500);
  expect_error_at(file.str(), 2, r2, 1);
}

TEST(PcapReaderDamaged, CutAtARecordBoundaryIsAShorterValidFile) {
  TempFile file("cut-boundary.pcap");
  const Bytes full = three_record_file(file, 100);
  file.write(full, record_offset(3, 100));
  auto r = open_ok(file.str());
  ASSERT_TRUE(r);
  const Drained d = drain(*r);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  EXPECT_EQ(d.meta.size(), 2u);
}

TEST(PcapReaderDamaged, HugeCapturedLength) {
  TempFile file("huge-caplen.pcap");
  Bytes b = three_record_file(file, 200);
  const std::size_t r2 = record_offset(2, 200);
  b.at(r2 + 8) = 0xFF;  // incl_len (little-endian u32 at +8) = 0x7FFFFFFF
  b.at(r2 + 9) = 0xFF;
  b.at(r2 + 10) = 0xFF;
  b.at(r2 + 11) = 0x7F;
  file.write(b);
  expect_error_at(file.str(), 2, r2, 1);
}

TEST(PcapReaderDamaged, CapturedLongerThanOriginal) {
  TempFile file("caplen-gt-len.pcap");
  Bytes b = three_record_file(file, 200);
  const std::size_t r3 = record_offset(3, 200);
  b.at(r3 + 12) = 10;  // orig_len = 10 < incl_len
  b.at(r3 + 13) = 0;
  b.at(r3 + 14) = 0;
  b.at(r3 + 15) = 0;
  file.write(b);
  expect_error_at(file.str(), 3, r3, 2);
}

TEST(PcapReaderDamaged, SubSecondFieldOutOfRange) {
  TempFile file("bad-usec.pcap");
  Bytes b = three_record_file(file, 50, PcapTimeResolution::kMicro);
  const std::size_t r2 = record_offset(2, 50);
  const uint32_t usec = 1'500'000;  // a microsecond field must be < 10^6
  std::memcpy(&b[r2 + 4], &usec, 4);
  file.write(b);
  expect_error_at(file.str(), 2, r2, 1);
}

TEST(PcapReaderDamaged, PcapngCutInsideABlock) {
  test::io::PcapngBuilder b(kLinktypeEthernet);
  for (int i = 0; i < 4; ++i) {
    b.packet(test::io::ethernet(0x0800, test::io::ipv4_udp(kSensorIp, kHostIp, 2368, 2368, Bytes(1206, 5))),
             1'000'000'000ULL * static_cast<uint64_t>(i + 1));
  }
  TempFile file("ng-cut.pcapng");
  file.write(b.bytes, b.packet_offsets[3] + 30);
  expect_error_at(file.str(), 4, b.packet_offsets[3], 3);
}

TEST(PcapReaderDamaged, GarbageAfterAValidFileHeader) {
  TempFile file("garbage-body.pcap");
  Bytes b = three_record_file(file, 10);
  b.resize(kFileHeader);
  b.insert(b.end(), 100, 0xAB);
  file.write(b);
  expect_error_at(file.str(), 1, kFileHeader, 0);
}

TEST(PcapReaderDamaged, OpenRejectsNonCaptures) {
  TempFile garbage("garbage.pcap");
  garbage.write(test::io::payload_bytes(300, 77));
  auto r = PcapReader::open(garbage.str());
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("not a pcap"), std::string::npos) << r.error;

  TempFile empty("empty.pcap");
  empty.write({});
  r = PcapReader::open(empty.str());
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("empty"), std::string::npos) << r.error;

  TempFile header_cut("header-cut.pcap");
  const Bytes full = three_record_file(header_cut, 10);
  header_cut.write(full, 10);
  r = PcapReader::open(header_cut.str());
  EXPECT_FALSE(r.ok()) << "a 10-byte file header must not open";

  r = PcapReader::open("/nonexistent/drivable/x.pcap");
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("/nonexistent/drivable/x.pcap"), std::string::npos) << r.error;

  r = PcapReader::open(std::filesystem::temp_directory_path().string());
  EXPECT_FALSE(r.ok());
}

TEST(PcapReaderDamaged, UnsupportedLinkTypeIsAnOpenError) {
  TempFile file("link-147.pcap");
  {
    PcapWriterOptions o;
    o.link_type = 147;  // LINKTYPE_USER0
    PcapWriter w(file.str(), o);
    ASSERT_TRUE(w.write_frame(Bytes(20, 0), 1));
  }
  auto r = PcapReader::open(file.str());
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("link type"), std::string::npos) << r.error;
}

TEST(PcapReader, OpenStreamOverMemory) {
  TempFile file("memory.pcap");
  const Bytes b = three_record_file(file, 300);
  Bytes copy = b;
  std::FILE* f = ::fmemopen(copy.data(), copy.size(), "rb");
  ASSERT_NE(f, nullptr);
  auto r = PcapReader::open_stream(f, "<memory>");
  ASSERT_TRUE(r.ok()) << r.error;
  const Drained d = drain(*r.reader);
  EXPECT_EQ(d.last, ReadStatus::kEnd);
  EXPECT_EQ(d.meta.size(), 3u);
}

TEST(PortFilter, EmptyPassesAllAndSetPassesMembersOnly) {
  PortFilter any;
  EXPECT_TRUE(any.pass(1));
  PortFilter two{2368, 8308};
  EXPECT_TRUE(two.pass(2368));
  EXPECT_TRUE(two.pass(8308));
  EXPECT_FALSE(two.pass(2369));
  PortFilter full;
  for (uint16_t p = 1; p <= kMaxPortFilter; ++p) full.add(p);
  full.add(3);  // already present: no growth
  EXPECT_THROW(full.add(1000), std::length_error);
}

}  // namespace
}  // namespace drivable::drivers
