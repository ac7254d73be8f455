// Puts the datagrams of an encoded grid frame on the wire (Boost.Asio UDP, unicast or multicast with a TTL,
// nonblocking) and, with --output-pcap, into a capture of exactly those datagrams stamped with the scan's capture
// time, so a replay's output file is byte-identical run to run.
// Construction is setup (may throw); send() is hot path: no allocation, no exceptions, never blocks.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "config/config.h"
#include "drivers/common/pcap_writer.h"
#include "pipeline/output/asio.h"
#include "pipeline/output/grid_encoder.h"

namespace drivable::pipeline::output {

struct GridSenderOptions {
  std::string destination = "127.0.0.1";  // IPv4 unicast or multicast
  uint16_t port = 7400;
  int multicast_ttl = 1;
  std::string multicast_interface;        // IPv4 address; empty = kernel's choice
  bool network = true;                    // false: pcap only (tests, offline conversion)
  std::string output_pcap;                // empty = none
  uint16_t source_port = 7401;            // UDP source port written into the pcap records

  static GridSenderOptions from(const config::OutputConfig& output, const std::string& output_pcap);
};

struct SenderCounters {
  uint64_t frames = 0;
  uint64_t datagrams = 0;      // handed to the kernel
  uint64_t bytes = 0;          // UDP payload bytes handed to the kernel
  uint64_t would_block = 0;    // socket buffer full: datagram dropped
  uint64_t send_errors = 0;    // any other send failure (no route, ...), datagram dropped
  uint64_t pcap_datagrams = 0;
  uint64_t pcap_errors = 0;
};

class GridSender {
 public:
  // Throws std::runtime_error / std::system_error when the socket or the pcap file cannot be set up.
  explicit GridSender(const GridSenderOptions& options);
  ~GridSender();
  GridSender(const GridSender&) = delete;
  GridSender& operator=(const GridSender&) = delete;

  // Sends every datagram of the encoder's last frame. `capture_time_ns`: time stamp of the pcap records
  // (the scan's capture time in replay, the host clock live); datagram i is stamped capture_time_ns + i.
  void send(const GridEncoder& encoder, int64_t capture_time_ns) noexcept;
  // Flushes the pcap file (end of run).
  void flush() noexcept;

  [[nodiscard]] const SenderCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] bool multicast() const noexcept { return multicast_; }

 private:
  GridSenderOptions options_;
  boost::asio::io_context io_;
  boost::asio::ip::udp::socket socket_;
  boost::asio::ip::udp::endpoint endpoint_;
  std::unique_ptr<drivers::PcapWriter> pcap_;
  uint32_t pcap_src_ip_ = 0;
  uint32_t pcap_dst_ip_ = 0;
  bool multicast_ = false;
  SenderCounters counters_;
};

}  // namespace drivable::pipeline::output
