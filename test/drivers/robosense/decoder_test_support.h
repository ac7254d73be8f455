// Test helpers shared by the RoboSense and Leishen driver tests (header-only: every *_test.cc is its own
// executable). A recording sink for the family loops, a frame pool for the real ScanAssembler, a synthetic
// scene with known returns, and the UDP datagrams of the real captures.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "drivers/common/encoder.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/common/sensor_model.h"
#include "test/drivers/common/pcap_udp.h"
#include "test/support/group_returns.h"
#include "test/support/scan_frame_pool.h"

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
class FramePool final : public test::PooledScanSink {
 public:
  using PooledScanSink::PooledScanSink;
  void publish(Scan& scan) noexcept override {
    published.push_back(scan);
    scan.image.clear();
    release(scan);
  }
  std::vector<Scan> published;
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
  // The return of layer 0 (range_of, intensity_of) or layer 1 (second_*), as a dual decoder lays them out.
  [[nodiscard]] float range_in_layer(int g, int laser, int layer) const {
    return layer == 0 ? range_of(g, laser) : second_range_of(g, laser);
  }
  [[nodiscard]] uint8_t intensity_in_layer(int g, int laser, int layer) const {
    return layer == 0 ? intensity_of(g, laser) : second_intensity_of(g, laser);
  }
  // Every return the scene holds, once per layer (two layers when dual).
  [[nodiscard]] std::size_t returns_held(bool dual) const {
    std::size_t n = 0;
    for (int g = 0; g < groups; ++g) {
      for (int l = 0; l < lasers; ++l) n += range_of(g, l) > 0.0f ? (dual ? 2 : 1) : 0;
    }
    return n;
  }
  // The group a return of a laser firing `firing_us` after its group start came from, by its time.
  [[nodiscard]] int group_at(int64_t time_ns, double firing_us) const {
    return static_cast<int>(std::lround((static_cast<double>(time_ns - t0_ns) * 1e-3 - firing_us) / period_us));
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
      encoder.add_group(
          test::group_returns(static_cast<float>(azimuth_of(g)), time_of(g), {range, intensity}, {second, second_i}, dual),
          out);
    }
    encoder.finish(out);
    return out;
  }
};

// UDP payloads of a capture with their destination port and time (testing::read_udp of pcap_udp.h).
using CapturedDatagram = testing::UdpRecord;

inline std::vector<CapturedDatagram> read_udp_capture(const std::filesystem::path& file) {
  return testing::read_udp(file.string());
}

}  // namespace drivable::drivers::test_support
