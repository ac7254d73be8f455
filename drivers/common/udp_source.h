// One UDP socket for one sensor port (data or aux), set up with Boost.Asio and read with batched recvmmsg.
//
// Setup (constructor) may throw (std::invalid_argument for bad options, std::system_error when the socket cannot be
// bound or the group joined). After that the ingest thread
// alternates wait_readable() (bounded wait, so it can check a stop flag) and drain() (nonblocking, no allocation,
// no exceptions: every buffer was sized from the options at construction). Packets from senders not in
// allowed_sources are dropped and counted; the kernel's own socket drop count (SO_RXQ_OVFL) and receive time
// stamps (SO_TIMESTAMPNS, CLOCK_REALTIME) are read from each datagram's control data.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "drivers/common/packet.h"

namespace drivable::drivers {

struct UdpSourceOptions {
  std::string bind_address = "0.0.0.0";  // IPv4 address to bind to; the multicast group itself also works
  uint16_t port = 0;                     // 0 = an ephemeral port (tests read it back with local_port())
  std::string multicast_group;           // IPv4 group to join; empty = none
  std::string multicast_interface;       // IPv4 address of the interface to join on; empty = kernel's choice
  int receive_buffer_bytes = 8 * 1024 * 1024;  // SO_RCVBUF request; 0 = keep the system default
  std::vector<std::string> allowed_sources;    // sender IPv4 addresses; empty = accept any
  std::size_t max_datagram_bytes = 2048;  // per-datagram buffer; longer datagrams are dropped and counted
  std::size_t batch_packets = 64;         // datagrams per recvmmsg call = most packets one drain() returns
  bool kernel_timestamps = true;          // ask for SO_TIMESTAMPNS (host clock after receipt otherwise)
  bool reuse_address = false;             // SO_REUSEADDR; always set when joining a multicast group
};

struct UdpSourceCounters {
  uint64_t datagrams = 0;          // datagrams taken from the socket
  uint64_t delivered = 0;          // handed out by drain()
  uint64_t dropped_source = 0;     // sender not in allowed_sources
  uint64_t dropped_oversize = 0;   // longer than max_datagram_bytes (MSG_TRUNC)
  uint64_t kernel_drops = 0;       // SO_RXQ_OVFL: datagrams the kernel dropped on this socket (buffer full)
  uint64_t receive_errors = 0;     // recvmmsg failures other than "nothing to read"
  uint64_t host_timestamps = 0;    // datagrams without a kernel time stamp, stamped with clock_gettime instead
  uint64_t full_batches = 0;       // drains that filled every slot (more was probably waiting)
};

enum class WaitResult : uint8_t { kReadable, kTimeout, kInterrupted, kError };

class UdpSource {
 public:
  explicit UdpSource(const UdpSourceOptions& options);
  ~UdpSource();
  UdpSource(const UdpSource&) = delete;
  UdpSource& operator=(const UdpSource&) = delete;

  // Everything the socket holds, up to batch_packets datagrams, without blocking. The views are valid until the
  // next drain(). Empty when nothing was waiting (or all of it was dropped by the source filter).
  [[nodiscard]] std::span<const Packet> drain() noexcept;
  // Blocks at most `timeout` until a datagram is waiting.
  [[nodiscard]] WaitResult wait_readable(std::chrono::nanoseconds timeout) noexcept;

  [[nodiscard]] const UdpSourceCounters& counters() const noexcept;
  [[nodiscard]] uint16_t local_port() const noexcept;
  [[nodiscard]] int native_handle() const noexcept;  // for a caller that polls several sources at once
  // SO_RCVBUF as the kernel reports it after the request. Linux doubles the request for its bookkeeping and caps
  // it at net.core.rmem_max (unless CAP_NET_ADMIN allowed SO_RCVBUFFORCE).
  [[nodiscard]] int granted_receive_buffer_bytes() const noexcept;
  [[nodiscard]] bool kernel_timestamps_enabled() const noexcept;
  [[nodiscard]] bool kernel_drop_count_enabled() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Parses a dotted-quad IPv4 address into host byte order; throws std::invalid_argument naming `what`.
uint32_t parse_ipv4(const std::string& text, const char* what);

}  // namespace drivable::drivers
