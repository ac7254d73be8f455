// Test helper: the UDP payloads of a capture (Ethernet + IPv4 + UDP only, as the real captures are), read with
// libpcap directly so driver tests do not depend on the daemon's pcap reader.
#pragma once

#include <pcap/pcap.h>

#include <cstdint>
#include <string>
#include <vector>

namespace drivable::drivers::testing {

struct UdpRecord {
  std::vector<uint8_t> payload;
  int64_t time_ns = 0;
  uint16_t src_port = 0;
  uint16_t dst_port = 0;
};

// Every IPv4 UDP datagram of the file (non-UDP frames skipped, counted in `skipped`). Empty on open failure.
inline std::vector<UdpRecord> read_udp(const std::string& path, int* skipped = nullptr) {
  std::vector<UdpRecord> out;
  char err[PCAP_ERRBUF_SIZE];
  pcap_t* p = pcap_open_offline(path.c_str(), err);
  if (p == nullptr) return out;
  const int link = pcap_datalink(p);
  int skip = 0;
  pcap_pkthdr* h = nullptr;
  const u_char* d = nullptr;
  while (pcap_next_ex(p, &h, &d) == 1) {
    std::size_t off = 0;
    if (link == DLT_EN10MB) {
      if (h->caplen < 14) { ++skip; continue; }
      uint16_t type = static_cast<uint16_t>((d[12] << 8) | d[13]);
      off = 14;
      if (type == 0x8100 && h->caplen >= 18) {
        type = static_cast<uint16_t>((d[16] << 8) | d[17]);
        off = 18;
      }
      if (type != 0x0800) { ++skip; continue; }
    } else if (link != DLT_RAW) {
      ++skip;
      continue;
    }
    if (h->caplen < off + 28) { ++skip; continue; }
    const u_char* ip = d + off;
    const std::size_t ihl = static_cast<std::size_t>(ip[0] & 0x0F) * 4;
    if (ip[9] != 17 || h->caplen < off + ihl + 8) { ++skip; continue; }
    const u_char* udp = ip + ihl;
    const std::size_t udp_len = static_cast<std::size_t>((udp[4] << 8) | udp[5]);
    if (udp_len < 8 || off + ihl + udp_len > h->caplen) { ++skip; continue; }
    UdpRecord r;
    r.src_port = static_cast<uint16_t>((udp[0] << 8) | udp[1]);
    r.dst_port = static_cast<uint16_t>((udp[2] << 8) | udp[3]);
    r.payload.assign(udp + 8, udp + udp_len);
    r.time_ns = static_cast<int64_t>(h->ts.tv_sec) * 1'000'000'000 + static_cast<int64_t>(h->ts.tv_usec) * 1000;
    out.push_back(std::move(r));
  }
  pcap_close(p);
  if (skipped != nullptr) *skipped = skip;
  return out;
}

}  // namespace drivable::drivers::testing
