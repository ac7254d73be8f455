// Hand-built link-layer frames and pcapng files for the packet-source tests. Layouts from the tcpdump.org link-type
// pages (LINKTYPE_LINUX_SLL, LINKTYPE_LINUX_SLL2) and the pcapng draft (draft-ietf-opsawg-pcapng: SHB, IDB, EPB).
// Deliberately independent of PcapWriter's framing except where a test says it uses build_eth_ipv4_udp_header.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <unistd.h>

namespace drivable::test::io {

using Bytes = std::vector<uint8_t>;

inline void append16(Bytes& b, uint16_t v) {  // big-endian (network order)
  b.push_back(static_cast<uint8_t>(v >> 8));
  b.push_back(static_cast<uint8_t>(v));
}
inline void append32(Bytes& b, uint32_t v) {
  append16(b, static_cast<uint16_t>(v >> 16));
  append16(b, static_cast<uint16_t>(v));
}
inline void append_le16(Bytes& b, uint16_t v) {
  b.push_back(static_cast<uint8_t>(v));
  b.push_back(static_cast<uint8_t>(v >> 8));
}
inline void append_le32(Bytes& b, uint32_t v) {
  append_le16(b, static_cast<uint16_t>(v));
  append_le16(b, static_cast<uint16_t>(v >> 16));
}

// A deterministic payload whose bytes depend on `seed`, so mixed-up packets are noticed.
inline Bytes payload_bytes(std::size_t n, uint8_t seed) {
  Bytes p(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<uint8_t>(seed * 31u + i * 7u);
  return p;
}

// IPv4 header (no options, checksum left 0: the reader does not check it) + UDP header + payload.
inline Bytes ipv4_udp(uint32_t src, uint32_t dst, uint16_t sport, uint16_t dport, const Bytes& payload,
                      uint16_t frag_field = 0x4000, uint8_t protocol = 17) {
  Bytes b;
  b.push_back(0x45);
  b.push_back(0);
  append16(b, static_cast<uint16_t>(20 + 8 + payload.size()));
  append16(b, 0x1234);
  append16(b, frag_field);
  b.push_back(64);
  b.push_back(protocol);
  append16(b, 0);
  append32(b, src);
  append32(b, dst);
  append16(b, sport);
  append16(b, dport);
  append16(b, static_cast<uint16_t>(8 + payload.size()));
  append16(b, 0);
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

inline Bytes ethernet(uint16_t ethertype, const Bytes& body, const std::vector<uint16_t>& vlan_tpids = {}) {
  Bytes b = {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x60, 0x76, 0x88, 0x00, 0x00, 0x01};
  uint16_t vid = 100;
  for (uint16_t tpid : vlan_tpids) {
    append16(b, tpid);
    append16(b, vid++);  // TCI: priority 0, VLAN id
  }
  append16(b, ethertype);
  b.insert(b.end(), body.begin(), body.end());
  return b;
}

// Linux cooked v1: packet type, ARPHRD, address length, 8 address bytes, protocol.
inline Bytes sll(uint16_t protocol, const Bytes& body) {
  Bytes b;
  append16(b, 0);  // sent to us
  append16(b, 1);  // ARPHRD_ETHER
  append16(b, 6);
  for (uint8_t m : {0x60, 0x76, 0x88, 0x00, 0x00, 0x01, 0x00, 0x00}) b.push_back(m);
  append16(b, protocol);
  b.insert(b.end(), body.begin(), body.end());
  return b;
}

// Linux cooked v2: protocol, reserved, interface index, ARPHRD, packet type, address length, 8 address bytes.
inline Bytes sll2(uint16_t protocol, const Bytes& body) {
  Bytes b;
  append16(b, protocol);
  append16(b, 0);
  append32(b, 3);
  append16(b, 1);
  b.push_back(0);
  b.push_back(6);
  for (uint8_t m : {0x60, 0x76, 0x88, 0x00, 0x00, 0x01, 0x00, 0x00}) b.push_back(m);
  b.insert(b.end(), body.begin(), body.end());
  return b;
}

// A little-endian pcapng file: one section, one interface with nanosecond resolution (if_tsresol = 9).
class PcapngBuilder {
 public:
  explicit PcapngBuilder(uint16_t link_type) {
    Bytes shb;
    append_le32(shb, 0x1A2B3C4D);  // byte-order magic
    append_le16(shb, 1);
    append_le16(shb, 0);
    append_le32(shb, 0xFFFFFFFF);  // section length -1: unknown
    append_le32(shb, 0xFFFFFFFF);
    block(0x0A0D0D0A, shb);
    Bytes idb;
    append_le16(idb, link_type);
    append_le16(idb, 0);
    append_le32(idb, 65535);
    append_le16(idb, 9);  // if_tsresol
    append_le16(idb, 1);
    idb.push_back(9);     // 10^-9 s
    idb.insert(idb.end(), 3, 0);
    append_le32(idb, 0);  // opt_endofopt
    block(0x00000001, idb);
  }
  void packet(const Bytes& frame, uint64_t time_ns) {
    Bytes epb;
    append_le32(epb, 0);  // interface 0
    append_le32(epb, static_cast<uint32_t>(time_ns >> 32));
    append_le32(epb, static_cast<uint32_t>(time_ns));
    append_le32(epb, static_cast<uint32_t>(frame.size()));
    append_le32(epb, static_cast<uint32_t>(frame.size()));
    epb.insert(epb.end(), frame.begin(), frame.end());
    while (epb.size() % 4 != 0) epb.push_back(0);
    packet_offsets.push_back(bytes.size());
    block(0x00000006, epb);
  }
  // A block libpcap skips (a custom block that must not be copied, type 0x40000BAD).
  void custom_block() {
    Bytes body;
    append_le32(body, 32473);  // private enterprise number reserved for examples (RFC 5612)
    append_le32(body, 0);
    block(0x40000BAD, body);
  }
  Bytes bytes;
  std::vector<std::size_t> packet_offsets;  // start of each EPB

 private:
  void block(uint32_t type, const Bytes& body) {
    const auto total = static_cast<uint32_t>(12 + body.size());
    append_le32(bytes, type);
    append_le32(bytes, total);
    bytes.insert(bytes.end(), body.begin(), body.end());
    append_le32(bytes, total);
  }
};

// A file in the test's temporary folder, removed at the end of the test.
class TempFile {
 public:
  explicit TempFile(const std::string& stem)
      : path_(std::filesystem::temp_directory_path() /
              ("drivable-io-" + std::to_string(::getpid()) + "-" + stem)) {}
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::string str() const { return path_.string(); }
  void write(const Bytes& b, std::size_t size = SIZE_MAX) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(std::min(size, b.size())));
  }
  [[nodiscard]] Bytes read() const {
    std::ifstream in(path_, std::ios::binary);
    return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }

 private:
  std::filesystem::path path_;
};

}  // namespace drivable::test::io
