// Reads UDP datagrams out of a capture file (classic pcap, microsecond or nanosecond, either byte order, and
// pcapng) through libpcap. Link types: Ethernet (with 802.1Q / 802.1ad / QinQ VLAN tags), Linux cooked capture
// SLL and SLL2, raw IP, BSD loopback. IPv4 UDP only; everything else is skipped and counted by kind.
//
// Setup (open) returns a detailed error value; next() is the per-packet path: no allocation (libpcap reads into
// its own buffer, sized once), no exceptions, status values. A truncated or corrupt file stops with an error that
// names the packet record (1-based, as Wireshark numbers frames) and the byte offset where that record starts.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>

#include "drivers/common/packet.h"

namespace drivable::drivers {

// Why a captured frame was not handed out. kUdp = it was.
enum class FrameKind : uint8_t {
  kUdp = 0,
  kOtherPort,     // IPv4 UDP, but not to one of the requested destination ports
  kNonIp,         // ARP, LLDP, any other ethertype or link protocol
  kIpv6,
  kNonUdp,        // IPv4 carrying TCP, ICMP, ...
  kIpFragment,    // IPv4 fragment (more-fragments flag or non-zero offset): not reassembled
  kTruncated,     // the capture holds fewer bytes than the headers announce (snap length, cut frame)
  kMalformed,     // header fields that cannot be right (IHL < 5, UDP length < 8, VLAN stack too deep, ...)
  kCount
};

const char* to_string(FrameKind k) noexcept;

// Skipped traffic by kind plus totals; indexed by FrameKind.
struct PcapCounters {
  uint64_t records = 0;                // packet records read from the file
  uint64_t delivered = 0;              // UDP datagrams handed out by next()
  uint64_t time_regressions = 0;       // a record stamped earlier than the one before it (kept, not an error)
  uint64_t ip_length_wrong = 0;        // delivered although the IPv4 total length overstated the frame (see .cc)
  std::array<uint64_t, static_cast<std::size_t>(FrameKind::kCount)> skipped{};  // kUdp slot unused
  [[nodiscard]] uint64_t skipped_of(FrameKind k) const noexcept { return skipped[static_cast<std::size_t>(k)]; }
};

enum class CaptureFormat : uint8_t { kPcapMicro, kPcapNano, kPcapng };

struct PcapReadError {
  uint64_t record = 0;   // 1-based number of the packet record that could not be read
  uint64_t offset = 0;   // byte offset from the start of the file where that record (pcapng: block) starts
  std::string message;   // libpcap's message or our own check, with record and offset spelled out
};

enum class ReadStatus : uint8_t { kPacket, kEnd, kError };

// Up to this many destination ports can be selected (a sensor's data and aux port, a few sensors).
inline constexpr std::size_t kMaxPortFilter = 8;

class PortFilter {
 public:
  PortFilter() = default;  // empty: every port passes
  PortFilter(std::initializer_list<uint16_t> ports);
  void add(uint16_t port);  // throws std::length_error past kMaxPortFilter; port 0 is ignored
  [[nodiscard]] bool pass(uint16_t port) const noexcept;
  [[nodiscard]] bool empty() const noexcept { return count_ == 0; }

 private:
  std::array<uint16_t, kMaxPortFilter> ports_{};
  std::size_t count_ = 0;
};

// Oddities of a frame that was still delivered.
struct FrameQuirks {
  bool ip_total_length_wrong = false;  // IPv4 total length longer than the frame while the UDP length fits in it
};

// Turns one captured frame of link type `dlt` (libpcap DLT_* value) into a Packet (time left untouched).
// Returns kUdp and fills `out` (payload trimmed to the UDP length, link padding removed) or the reason to skip.
FrameKind classify_frame(int dlt, std::span<const uint8_t> frame, Packet& out, FrameQuirks* quirks = nullptr) noexcept;

// True for the link types classify_frame understands.
bool supported_link_type(int dlt) noexcept;

class PcapReader {
 public:
  struct OpenResult;

  // Opens a capture file. Fails (no reader, error set) when the file is missing, not a capture, or of an
  // unsupported link type.
  static OpenResult open(const std::string& path, const PortFilter& ports = {});
  // Same over an open stream (e.g. fmemopen for fuzzing); the reader takes ownership of `file` on success and on
  // failure. `name` is used in messages.
  static OpenResult open_stream(std::FILE* file, const std::string& name, const PortFilter& ports = {});

  ~PcapReader();
  PcapReader(const PcapReader&) = delete;
  PcapReader& operator=(const PcapReader&) = delete;

  // The next UDP datagram passing the port filter. On kPacket `out.payload` is valid until the next call.
  // After kEnd or kError every further call returns the same status.
  [[nodiscard]] ReadStatus next(Packet& out) noexcept;

  [[nodiscard]] const PcapCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const PcapReadError& error() const noexcept { return error_; }  // valid after kError
  [[nodiscard]] int link_type() const noexcept { return dlt_; }
  [[nodiscard]] CaptureFormat format() const noexcept { return format_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }

 private:
  PcapReader() = default;
  ReadStatus fail(uint64_t offset, const char* what) noexcept;
  [[nodiscard]] bool record_header_plausible(uint32_t caplen, uint32_t len, int64_t nsec) noexcept;

  struct PcapCloser {
    void operator()(void* p) const noexcept;
  };
  std::unique_ptr<void, PcapCloser> pcap_;  // pcap_t*, kept opaque so users need not include <pcap.h>
  std::FILE* file_ = nullptr;               // owned by pcap_ (pcap_close closes it); used for ftell
  std::string name_;
  PortFilter ports_;
  int dlt_ = 0;
  CaptureFormat format_ = CaptureFormat::kPcapMicro;
  uint64_t file_bytes_ = 0;  // 0 = unknown (stream without a size)
  int64_t last_time_ns_ = 0;
  ReadStatus final_ = ReadStatus::kPacket;  // kEnd / kError once reached
  PcapCounters counters_;
  PcapReadError error_;
};

struct PcapReader::OpenResult {
  std::unique_ptr<PcapReader> reader;
  std::string error;  // empty on success
  [[nodiscard]] bool ok() const noexcept { return reader != nullptr; }
};

}  // namespace drivable::drivers
