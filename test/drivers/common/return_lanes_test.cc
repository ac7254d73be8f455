// ScanAssembler::add(const ReturnLanes&) against add(std::span<const Return>): two assemblers fed the same firing
// groups, one as lanes and one as the kept lanes' Returns, must publish the same scans bit for bit (every image
// buffer, the scan header, the counters). The stream crosses the cut several times, runs backwards once, has
// lasers with large azimuth offsets, lanes that are not returns, zero ranges and lasers without a row, so both
// the four-lane path and its fallback are compared.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "drivers/common/scan_assembler.h"
#include "test/support/scan_frame_pool.h"

namespace drivable::drivers {
namespace {

class KeepingSink final : public test::PooledScanSink {
 public:
  using PooledScanSink::PooledScanSink;
  void publish(Scan& scan) noexcept override {
    published.push_back(scan);  // a copy: the frame goes back to the pool
    release(scan);
  }
  std::vector<Scan> published;
};

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_same_scan(const Scan& a, const Scan& b, std::size_t k) {
  SCOPED_TRACE(::testing::Message() << "scan " << k);
  EXPECT_EQ(a.sequence, b.sequence);
  EXPECT_EQ(a.start_time_ns, b.start_time_ns);
  EXPECT_EQ(a.end_time_ns, b.end_time_ns);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.gaps, b.gaps);
  EXPECT_EQ(a.complete, b.complete);
  EXPECT_EQ(a.received_packets, b.received_packets);
  const RangeImage& x = a.image;
  const RangeImage& y = b.image;
  EXPECT_TRUE(same_bits(x.range_m, y.range_m));
  EXPECT_TRUE(same_bits(x.x, y.x));
  EXPECT_TRUE(same_bits(x.y, y.y));
  EXPECT_TRUE(same_bits(x.z, y.z));
  EXPECT_TRUE(same_bits(x.azimuth_deg, y.azimuth_deg));
  EXPECT_TRUE(same_bits(x.time_offset_ns, y.time_offset_ns));
  EXPECT_TRUE(same_bits(x.intensity, y.intensity));
  EXPECT_TRUE(same_bits(x.return_index, y.return_index));
}

struct Case {
  bool transform = false;
  float cut_deg = 0.0f;
  int layers = 1;
  uint8_t layer = 0;
};

// 32 lanes per group; the calibration has 30 lasers, so lanes 30 and 31 have no row.
void run_case(const Case& c) {
  constexpr int kLanes = 32;
  Calibration cal;
  cal.lasers = 30;
  for (int l = 0; l < cal.lasers; ++l) {
    cal.laser[static_cast<std::size_t>(l)].elevation_deg = -25.0f + 1.5f * static_cast<float>((l * 7) % 30);
    cal.laser[static_cast<std::size_t>(l)].azimuth_offset_deg = 0.7f * static_cast<float>(l % 9 - 4);
  }
  const ImageGeometry g = make_geometry(cal, 1800, c.layers);
  AssemblerOptions o;
  o.groups_per_packet = 12;
  if (c.cut_deg != 0.0f) o.cut_azimuth_deg = c.cut_deg;
  if (c.transform) {
    Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
    t.linear() = (Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(-0.05f, Eigen::Vector3f::UnitY()))
                     .toRotationMatrix();
    t.translation() = Eigen::Vector3f(1.2f, -0.4f, 1.9f);
    o.sensor_to_vehicle = t;
  }
  KeepingSink lanes_sink(g, 4), returns_sink(g, 4);
  ScanAssembler by_lanes(g, o, lanes_sink);
  ScanAssembler by_returns(g, o, returns_sink);

  // Lane arrays padded to a multiple of four (the ReturnLanes contract).
  std::array<float, kMaxLasers> az{}, range{}, x{}, y{}, z{};
  std::array<uint8_t, kMaxLasers> keep{};
  std::array<uint8_t, 3 * kMaxLasers> records{};  // intensity every third byte, as in a packet
  std::array<int64_t, kMaxLasers> firing{};
  for (int l = 0; l < kLanes; ++l) firing[static_cast<std::size_t>(l)] = 1'000 * ((l * 5) % 16);

  const float step = 0.2f;
  int64_t t = 5'000'000'000;
  float group_az = 10.0f;
  for (int gi = 0; gi < 6000; ++gi) {
    // One jump backwards (an out-of-order packet), otherwise a steady spin.
    const float a = gi == 3100 ? std::fmod(group_az + 360.0f - 3.0f, 360.0f) : group_az;
    by_lanes.begin_group(a, t);
    by_returns.begin_group(a, t);
    std::vector<Return> returns;
    for (int l = 0; l < kLanes; ++l) {
      const auto li = static_cast<std::size_t>(l);
      const int k = (gi * 31 + l * 17) % 101;
      az[li] = std::fmod(a + 0.7f * static_cast<float>(l % 9 - 4) + 720.0f, 360.0f);
      range[li] = k == 3 ? 0.0f : 1.0f + 0.37f * static_cast<float>(k);
      x[li] = range[li] * std::cos(az[li] * 0.0174533f);
      y[li] = -range[li] * std::sin(az[li] * 0.0174533f);
      z[li] = 0.01f * static_cast<float>(k - 50);
      keep[li] = k % 11 == 0 ? 0 : 1;
      records[3 * li] = static_cast<uint8_t>(k + l);
      if (keep[li] == 0) continue;
      Return r;
      r.azimuth_deg = az[li];
      r.range_m = range[li];
      r.x = x[li];
      r.y = y[li];
      r.z = z[li];
      r.time_ns = t + firing[li];
      r.laser = static_cast<uint16_t>(l);
      r.intensity = records[3 * li];
      r.layer = c.layer;
      r.return_index = 1;
      returns.push_back(r);
    }
    ReturnLanes rl;
    rl.first_laser = 0;
    rl.count = kLanes;
    rl.azimuth_deg = az.data();
    rl.range_m = range.data();
    rl.x = x.data();
    rl.y = y.data();
    rl.z = z.data();
    rl.keep = keep.data();
    rl.intensity = records.data();
    rl.intensity_stride = 3;
    rl.time_ns = t;
    rl.firing_ns = firing.data();
    rl.firing_min_ns = 0;
    rl.firing_max_ns = 15'000;
    rl.layer = c.layer;
    rl.return_index = 1;
    by_lanes.add(rl);
    by_returns.add(std::span<const Return>(returns));
    if (gi % 12 == 11) {
      by_lanes.end_packet(t);
      by_returns.end_packet(t);
    }
    group_az = std::fmod(group_az + step, 360.0f);
    t += 55'296;
  }
  by_lanes.flush(t);
  by_returns.flush(t);

  ASSERT_GE(lanes_sink.published.size(), 4u);  // the stream crossed the cut several times
  ASSERT_EQ(lanes_sink.published.size(), returns_sink.published.size());
  for (std::size_t k = 0; k < lanes_sink.published.size(); ++k) {
    expect_same_scan(lanes_sink.published[k], returns_sink.published[k], k);
  }
  const AssemblerCounters& p = by_lanes.counters();
  const AssemblerCounters& q = by_returns.counters();
  EXPECT_EQ(p.returns_invalid, q.returns_invalid);
  EXPECT_GT(p.returns_invalid, 0u);  // zero ranges and lasers without a row were offered
  EXPECT_EQ(p.returns_late, q.returns_late);
  EXPECT_EQ(p.pixel_collisions, q.pixel_collisions);
  EXPECT_EQ(p.time_offset_clamped, q.time_offset_clamped);
  EXPECT_EQ(p.groups_backward, q.groups_backward);
  EXPECT_EQ(p.scans_published, q.scans_published);
}

TEST(ReturnLanes, SameScansAsReturnsInSensorFrame) { run_case({}); }

TEST(ReturnLanes, SameScansAsReturnsWithMountTransform) { run_case({.transform = true}); }

TEST(ReturnLanes, SameScansAsReturnsWithCutAndSecondLayer) {
  run_case({.transform = true, .cut_deg = 123.4f, .layers = 2, .layer = 1});
}

TEST(ReturnLanes, LayerOutsideImageCountsEveryKeptLaneInvalid) {
  // layer 1 on a one-layer image: add() rejects each return, so must the lanes path.
  run_case({.layers = 1, .layer = 1});
}

}  // namespace
}  // namespace drivable::drivers
