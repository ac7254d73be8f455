// Writes classic pcap files (microsecond or nanosecond time stamps, host byte order as libpcap writes them).
// write_udp() frames a payload as Ethernet + IPv4 + UDP with correct lengths and checksums, so Wireshark and
// PcapReader read it back; write_frame() stores a frame built by the caller under the file's link type (tests use
// it for SLL, SLL2, VLAN-tagged and raw-IP frames). Used by the simulator and by `drivabled --output-pcap`.
//
// Opening may throw; writes return false and count on failure (disk full, oversize payload), never throw, and do
// not allocate: the frame header is built in a fixed buffer and the payload goes straight to the stdio buffer.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

#include "drivers/common/packet.h"

namespace drivable::drivers {

enum class PcapTimeResolution : uint8_t { kMicro, kNano };

// Link-type numbers as stored in the file header (tcpdump.org LINKTYPE_* registry).
inline constexpr uint32_t kLinktypeEthernet = 1;
inline constexpr uint32_t kLinktypeRaw = 101;
inline constexpr uint32_t kLinktypeLinuxSll = 113;
inline constexpr uint32_t kLinktypeLinuxSll2 = 276;

inline constexpr std::size_t kEthIpv4UdpHeaderBytes = 14 + 20 + 8;  // the spec's "frame offset = payload + 42"
inline constexpr std::size_t kMaxUdpPayloadBytes = 65535 - 20 - 8;

using MacAddress = std::array<uint8_t, 6>;

struct PcapWriterOptions {
  PcapTimeResolution resolution = PcapTimeResolution::kNano;
  uint32_t link_type = kLinktypeEthernet;  // write_udp() requires Ethernet
  uint32_t snap_length = 65535;            // frames longer than this are stored cut (caplen < len)
  MacAddress src_mac{0x60, 0x76, 0x88, 0x00, 0x00, 0x01};  // 60:76:88 is Velodyne's OUI; a made-up unit
  // Destination MAC; all-ones (broadcast) is also used whenever the destination IP is a broadcast address.
  MacAddress dst_mac{0x02, 0x00, 0x00, 0x00, 0x00, 0x02};  // locally administered unicast
  bool udp_checksum = true;  // false writes 0 ("no checksum", allowed for IPv4)
};

// One's-complement sum of 16-bit big-endian words (RFC 1071), folded, not inverted; `initial` chains calls.
uint32_t internet_checksum_add(std::span<const uint8_t> bytes, uint32_t initial = 0) noexcept;
// The IPv4 header checksum over `header` (its checksum field must be zero or is included as stored).
uint16_t ipv4_header_checksum(std::span<const uint8_t> header) noexcept;

// Builds the 42-byte Ethernet + IPv4 + UDP header for `payload` (addresses/ports from `meta`, its payload ignored).
// `ip_id` is the IPv4 identification field. Returns the header bytes written (42), or 0 if the payload is too big.
std::size_t build_eth_ipv4_udp_header(std::span<uint8_t, kEthIpv4UdpHeaderBytes> out, const Packet& meta,
                                      std::span<const uint8_t> payload, const PcapWriterOptions& options,
                                      uint16_t ip_id, bool with_udp_checksum) noexcept;

struct PcapWriterCounters {
  uint64_t records = 0;        // records written
  uint64_t bytes = 0;          // file bytes written, headers included
  uint64_t write_errors = 0;   // stdio write failures (disk full, I/O error)
  uint64_t rejected = 0;       // payload too large for one UDP datagram, or write_udp on a non-Ethernet file
};

class PcapWriter {
 public:
  // Creates (truncates) `path` and writes the file header. Throws std::system_error when it cannot.
  PcapWriter(const std::string& path, const PcapWriterOptions& options = {});
  ~PcapWriter();
  PcapWriter(const PcapWriter&) = delete;
  PcapWriter& operator=(const PcapWriter&) = delete;

  // One UDP datagram: `packet.payload` framed with its addresses and ports, stamped `packet.time_ns`.
  [[nodiscard]] bool write_udp(const Packet& packet) noexcept;
  // One frame of the file's link type, stamped `time_ns`; `original_length` 0 = the frame's size.
  [[nodiscard]] bool write_frame(std::span<const uint8_t> frame, int64_t time_ns,
                                 uint32_t original_length = 0) noexcept;
  // Pushes buffered records to the file; false on an I/O error.
  [[nodiscard]] bool flush() noexcept;
  // Flushes and closes; later writes fail. Returns false if anything failed since opening.
  bool close() noexcept;

  [[nodiscard]] const PcapWriterCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  bool write_record(std::span<const uint8_t> head, std::span<const uint8_t> body, int64_t time_ns,
                    uint32_t original_length) noexcept;

  std::FILE* file_ = nullptr;
  std::string path_;
  PcapWriterOptions options_;
  uint16_t ip_id_ = 0;
  PcapWriterCounters counters_;
};

}  // namespace drivable::drivers
