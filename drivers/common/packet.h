// A received UDP datagram as the decoders see it, from a live socket (UdpSource) or a capture (PcapReader).
// A view: `payload` points into the source's own buffer and stays valid until the source's next read call.
#pragma once

#include <cstdint>
#include <span>

namespace drivable::drivers {

struct Packet {
  std::span<const uint8_t> payload;  // UDP payload only (no Ethernet/IP/UDP headers, no link padding)
  // Capture time (replay) or kernel receive timestamp (live), CLOCK_REALTIME, ns since the epoch.
  int64_t time_ns = 0;
  uint32_t src_ip = 0;    // IPv4, host byte order (192.168.1.201 = 0xC0A801C9)
  uint32_t dst_ip = 0;    // IPv4, host byte order
  uint16_t src_port = 0;  // host byte order
  uint16_t dst_port = 0;  // host byte order
};

// Dotted-quad helper for setup code and tests: 192.168.1.201 -> 0xC0A801C9.
constexpr uint32_t ipv4(uint8_t a, uint8_t b, uint8_t c, uint8_t d) noexcept {
  return (uint32_t{a} << 24) | (uint32_t{b} << 16) | (uint32_t{c} << 8) | uint32_t{d};
}

}  // namespace drivable::drivers
