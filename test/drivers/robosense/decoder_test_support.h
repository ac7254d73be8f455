// Test helpers shared by the RoboSense and Leishen driver tests (header-only: every *_test.cc is its own
// executable). A recording sink for the family loops, a frame pool for the real ScanAssembler, a synthetic
// scene with known returns, and a minimal libpcap reader for the real captures.
#pragma once

#include <pcap/pcap.h>

#include <cmath>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include "drivers/common/encoder.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/common/sensor_model.h"

namespace drivable::drivers::test_support {

// Stands in for the ScanAssembler in front of RoboSenseCore / LeishenCore: keeps every call.
struct Recorder {
  struct Group {
    float azimuth_deg = 0.0f;
    int64_t time_ns = 0;
  };
  std::vector<Group> groups;
  std::vector<Return> returns;
  int packets = 0;
  void begin_group(float azimuth_deg, int64_t time_ns) noexcept { groups.push_back({azimuth_deg, time_ns}); }
  void add(const Return& r) noexcept { returns.push_back(r); }
  void end_packet(int64_t /*arrival_ns*/) noexcept { ++packets; }
  void clear() {
    groups.clear();
    returns.clear();
    packets = 0;
  }
};

// Frames for the real assembler; every published scan is kept (copied) for inspection.
class FramePool final : public ScanSink {
 public:
  FramePool(const ImageGeometry& g, int frames) : frames_(static_cast<std::size_t>(frames)) {
    for (Scan& s : frames_) {
      s.image.allocate(g.rows, g.cols, g.layers);
      free_.push_back(&s);
    }
  }
  Scan* acquire() noexcept override {
    if (free_.empty()) return nullptr;
    Scan* s = free_.front();
    free_.pop_front();
    return s;
  }
  void publish(Scan& scan) noexcept override {
    published.push_back(scan);
    scan.image.clear();
    free_.push_back(&scan);
  }
  std::vector<Scan> published;

 private:
  std::deque<Scan> frames_;
  std::deque<Scan*> free_;
};

// A scene whose returns are known exactly: group g at azimuth g * step, laser l at range_of(g, l).
struct Scene {
  int groups = 0;
  int lasers = 0;
  double step_deg = 0.0;                      // azimuth step between groups
  double start_deg = 0.0;                     // azimuth of group 0
  double period_us = 0.0;                     // time between groups
  int64_t t0_ns = 1'700'000'000'000'000'000;  // 2023-11-14, whole second
  double max_range_m = 100.0;

  [[nodiscard]] double azimuth_of(int g) const { return std::fmod(start_deg + g * step_deg, 360.0); }
  [[nodiscard]] int64_t time_of(int g) const { return t0_ns + std::llround(g * period_us * 1000.0); }
  // Strongest (first) return; 0 = no return for a few (group, laser) pairs.
  [[nodiscard]] float range_of(int g, int laser) const {
    if ((g * 7 + laser * 3) % 53 == 0) return 0.0f;
    return static_cast<float>(std::fmod(1.5 + 0.61 * laser + 0.173 * (g % 211), max_range_m * 0.6 - 1.5) + 1.5);
  }
  [[nodiscard]] float second_range_of(int g, int laser) const {
    const float r = range_of(g, laser);
    return r == 0.0f ? 0.0f : r + 4.0f;
  }
  [[nodiscard]] uint8_t intensity_of(int g, int laser) const { return static_cast<uint8_t>((g * 5 + laser) % 256); }
  [[nodiscard]] uint8_t second_intensity_of(int g, int laser) const {
    return static_cast<uint8_t>((g * 3 + laser + 100) % 256);
  }

  // Runs the scene through `encoder`; aux packets first when `with_aux`.
  std::vector<EncodedPacket> encode(PacketEncoder& encoder, bool dual, bool with_aux) const {
    std::vector<EncodedPacket> out;
    if (with_aux) encoder.aux_packets(t0_ns, out);
    std::vector<float> range(static_cast<std::size_t>(lasers)), second(static_cast<std::size_t>(lasers));
    std::vector<uint8_t> intensity(static_cast<std::size_t>(lasers)), second_i(static_cast<std::size_t>(lasers));
    for (int g = 0; g < groups; ++g) {
      for (int l = 0; l < lasers; ++l) {
        const auto i = static_cast<std::size_t>(l);
        range[i] = range_of(g, l);
        intensity[i] = intensity_of(g, l);
        second[i] = second_range_of(g, l);
        second_i[i] = second_intensity_of(g, l);
      }
      GroupReturns gr;
      gr.azimuth_deg = static_cast<float>(azimuth_of(g));
      gr.time_ns = time_of(g);
      gr.range_m = range;
      gr.intensity = intensity;
      if (dual) {
        gr.second_range_m = second;
        gr.second_intensity = second_i;
      }
      encoder.add_group(gr, out);
    }
    encoder.finish(out);
    return out;
  }
};

// UDP payloads of a classic pcap (Ethernet, optional 802.1Q, IPv4) with their destination port and time.
struct CapturedDatagram {
  std::vector<uint8_t> payload;
  uint16_t dst_port = 0;
  int64_t time_ns = 0;
};

inline std::vector<CapturedDatagram> read_udp_capture(const std::filesystem::path& file) {
  std::vector<CapturedDatagram> out;
  char error[PCAP_ERRBUF_SIZE] = {};
  pcap_t* pcap = pcap_open_offline(file.c_str(), error);
  if (pcap == nullptr) return out;
  pcap_pkthdr* header = nullptr;
  const u_char* data = nullptr;
  while (pcap_next_ex(pcap, &header, &data) == 1) {
    std::size_t off = 12;
    if (header->caplen < 14) continue;
    uint16_t ethertype = static_cast<uint16_t>((data[off] << 8) | data[off + 1]);
    off += 2;
    if (ethertype == 0x8100 && header->caplen >= off + 4) {
      ethertype = static_cast<uint16_t>((data[off + 2] << 8) | data[off + 3]);
      off += 4;
    }
    if (ethertype != 0x0800 || header->caplen < off + 20 || data[off + 9] != 17) continue;
    const std::size_t ihl = static_cast<std::size_t>(data[off] & 0x0F) * 4;
    const std::size_t udp = off + ihl;
    if (header->caplen < udp + 8) continue;
    const std::size_t length = static_cast<std::size_t>((data[udp + 4] << 8) | data[udp + 5]);
    if (length < 8 || header->caplen < udp + length) continue;
    CapturedDatagram d;
    d.dst_port = static_cast<uint16_t>((data[udp + 2] << 8) | data[udp + 3]);
    d.payload.assign(data + udp + 8, data + udp + length);
    d.time_ns = int64_t{header->ts.tv_sec} * 1'000'000'000 + int64_t{header->ts.tv_usec} * 1000;
    out.push_back(std::move(d));
  }
  pcap_close(pcap);
  return out;
}

}  // namespace drivable::drivers::test_support
