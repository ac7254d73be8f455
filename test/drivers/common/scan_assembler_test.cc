// The cut state machine and the range-image writer, one named edge case per test. Streams are synthetic: a
// sensor turning at a fixed step, packets of a few firing groups, a few lasers with known azimuth offsets.
#include "drivers/common/scan_assembler.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <functional>
#include <new>
#include <vector>

// Counts heap allocations so a test can show that the packet path makes none. AddressSanitizer owns operator
// new itself, so under it the counting is off and that one test skips.
#if defined(__SANITIZE_ADDRESS__)
#define DRIVABLE_COUNT_ALLOCATIONS 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DRIVABLE_COUNT_ALLOCATIONS 0
#endif
#endif
#ifndef DRIVABLE_COUNT_ALLOCATIONS
#define DRIVABLE_COUNT_ALLOCATIONS 1
#endif
namespace {
std::atomic<long> g_allocations{0};
}  // namespace
#if DRIVABLE_COUNT_ALLOCATIONS
// GCC 12 at -O2 takes free() in a replaced operator delete for a mismatch with operator new; the pair below
// is matched by construction (both use malloc/free).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpragmas"
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
#endif

namespace drivable::drivers {
namespace {

class PoolSink final : public ScanSink {
 public:
  PoolSink(const ImageGeometry& g, int frames) {
    for (int i = 0; i < frames; ++i) {
      frames_.emplace_back();
      frames_.back().image.allocate(g.rows, g.cols, g.layers);
    }
    for (auto& f : frames_) free_.push_back(&f);
    published.reserve(1024);
  }
  Scan* acquire() noexcept override {
    if (refuse_ > 0) {
      --refuse_;
      return nullptr;
    }
    if (free_.empty()) return nullptr;
    Scan* s = free_.back();
    free_.pop_back();
    return s;
  }
  void publish(Scan& scan) noexcept override { published.push_back(&scan); }
  void refuse_next(int n) { refuse_ = n; }
  std::vector<Scan*> published;

 private:
  std::deque<Scan> frames_;
  std::vector<Scan*> free_;
  int refuse_ = 0;
};

// A sensor turning `step_deg` per firing group, `gpp` groups per packet, one return per laser per group.
struct Stream {
  float start_deg = 10.0f;
  float step_deg = 0.2f;
  int gpp = 12;
  int64_t group_ns = 55'296;
  int64_t t0_ns = 1'000'000'000;
  std::vector<float> offsets = {0.0f, 0.0f, 0.0f, 0.0f};  // azimuth offset per laser, added

  [[nodiscard]] int lasers() const { return static_cast<int>(offsets.size()); }
  [[nodiscard]] float group_azimuth(int64_t g) const {
    return static_cast<float>(std::fmod(start_deg + static_cast<double>(g) * step_deg, 360.0));
  }
  [[nodiscard]] int64_t group_time(int64_t g) const { return t0_ns + g * group_ns; }
  [[nodiscard]] int64_t groups_per_rotation() const { return std::lround(360.0 / step_deg); }

  // Feeds packet `p` (groups p*gpp ...). `time_shift` moves its clock (pauses, sensor time jumps).
  void packet(ScanAssembler& a, int64_t p, int64_t time_shift = 0, int64_t group_shift = 0) const {
    for (int i = 0; i < gpp; ++i) {
      const int64_t g = p * gpp + i + group_shift;
      const float az = group_azimuth(g);
      const int64_t t = group_time(g) + time_shift;
      a.begin_group(az, t);
      for (int l = 0; l < lasers(); ++l) {
        Return r;
        float raz = az + offsets[static_cast<std::size_t>(l)];
        if (raz >= 360.0f) raz -= 360.0f;
        if (raz < 0.0f) raz += 360.0f;
        r.azimuth_deg = raz;
        r.range_m = 10.0f + static_cast<float>(l);
        r.x = 1.0f;
        r.y = 2.0f;
        r.z = 3.0f;
        r.time_ns = t + l * 1000;
        r.laser = static_cast<uint16_t>(l);
        r.intensity = static_cast<uint8_t>(l);
        a.add(r);
      }
    }
    a.end_packet(group_time(p * gpp + gpp - 1) + time_shift);
  }
  // Feeds packets [first, last) except where skip(p) is true.
  void run(ScanAssembler& a, int64_t first, int64_t last, const std::function<bool(int64_t)>& skip = {}) const {
    for (int64_t p = first; p < last; ++p) {
      if (skip && skip(p)) continue;
      packet(a, p);
    }
  }
};

Calibration four_lasers(std::vector<float> offsets = {0, 0, 0, 0}) {
  Calibration c;
  c.lasers = 4;
  const float elev[4] = {-1.0f, 1.0f, -2.0f, 2.0f};
  for (int i = 0; i < 4; ++i) {
    c.laser[static_cast<std::size_t>(i)].elevation_deg = elev[i];
    c.laser[static_cast<std::size_t>(i)].azimuth_offset_deg = offsets[static_cast<std::size_t>(i)];
  }
  return c;
}

struct Rig {
  explicit Rig(const Stream& s, AssemblerOptions o = {}, int frames = 16, int columns = 1800, int layers = 1)
      : stream(s),
        geometry(make_geometry(four_lasers(s.offsets), columns, layers)),
        sink(geometry, frames),
        assembler(geometry, o, sink) {}
  Stream stream;
  ImageGeometry geometry;
  PoolSink sink;
  ScanAssembler assembler;
};

// Pixels of a scan with a return, as (phase from the cut, time) pairs.
std::vector<float> azimuths_of(const Scan& s) {
  std::vector<float> out;
  for (std::size_t i = 0; i < s.image.range_m.size(); ++i) {
    if (s.image.range_m[i] > 0.0f) out.push_back(s.image.azimuth_deg[i]);
  }
  return out;
}

int64_t packets_per_rotation(const Stream& s) { return s.groups_per_rotation() / s.gpp; }

TEST(MakeGeometry, RowsSortedByElevationTiesByLaserId) {
  Calibration c;
  c.lasers = 5;
  const float elev[5] = {3.0f, -1.0f, 3.0f, -7.0f, 0.0f};
  for (int i = 0; i < 5; ++i) c.laser[static_cast<std::size_t>(i)].elevation_deg = elev[i];
  c.laser[2].azimuth_offset_deg = -4.2f;
  const ImageGeometry g = make_geometry(c, 100, 2);
  EXPECT_EQ(g.rows, 5);
  EXPECT_EQ(g.cols, 100);
  EXPECT_EQ(g.layers, 2);
  const int expected_row_to_laser[5] = {3, 1, 4, 0, 2};
  for (int r = 0; r < 5; ++r) EXPECT_EQ(g.row_to_laser[static_cast<std::size_t>(r)], expected_row_to_laser[r]);
  for (int r = 0; r < 5; ++r) EXPECT_EQ(g.laser_to_row[static_cast<std::size_t>(g.row_to_laser[static_cast<std::size_t>(r)])], r);
  for (int r = 1; r < 5; ++r) EXPECT_LE(g.row_elevation_deg[static_cast<std::size_t>(r - 1)], g.row_elevation_deg[static_cast<std::size_t>(r)]);
  EXPECT_FLOAT_EQ(g.max_azimuth_offset_deg, 4.2f);
  EXPECT_EQ(g.laser_to_row[5], -1);  // lasers past the calibration have no row
}

TEST(ScanAssembler, OneRotationPerScanAtTheWrap) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);  // 150
  rig.stream.run(rig.assembler, 0, 3 * ppr + 30);
  rig.assembler.flush(0);
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 4u);  // partial from 10 deg, two full, partial
  EXPECT_FALSE(pub[0]->complete);
  EXPECT_TRUE(pub[1]->complete);
  EXPECT_TRUE(pub[2]->complete);
  EXPECT_FALSE(pub[3]->complete);
  for (int i = 1; i <= 2; ++i) {
    EXPECT_EQ(pub[static_cast<std::size_t>(i)]->points, 1800u * 4u) << i;
    EXPECT_EQ(pub[static_cast<std::size_t>(i)]->gaps, 0u);
    EXPECT_NEAR(pub[static_cast<std::size_t>(i)]->coverage(), 1.0, 0.01);
    EXPECT_LT(pub[static_cast<std::size_t>(i)]->first_azimuth_deg, 0.2f + 1e-3f);
    EXPECT_GT(pub[static_cast<std::size_t>(i)]->last_azimuth_deg, 359.8f - 1e-3f);
  }
  // Rotation index: consecutive.
  for (std::size_t i = 0; i < pub.size(); ++i) EXPECT_EQ(pub[i]->sequence, i);
  // No point of a scan is later than the first point of the next one.
  for (std::size_t i = 0; i + 1 < pub.size(); ++i) EXPECT_LT(pub[i]->end_time_ns, pub[i + 1]->start_time_ns);
  // The first partial rotation started at 10 deg: everything it holds is in [10, 360).
  for (float az : azimuths_of(*pub[0])) EXPECT_GE(az, 10.0f - 1e-3f);
}

TEST(ScanAssembler, CutAngleIsTheBoundary) {
  AssemblerOptions o;
  o.cut_azimuth_deg = 90.0f;
  Rig rig(Stream{}, o);
  const int64_t ppr = packets_per_rotation(rig.stream);
  rig.stream.run(rig.assembler, 0, 2 * ppr + 10);
  auto& pub = rig.sink.published;
  ASSERT_GE(pub.size(), 2u);
  const Scan& full = *pub[1];
  EXPECT_TRUE(full.complete);
  EXPECT_EQ(full.points, 1800u * 4u);
  EXPECT_NEAR(full.first_azimuth_deg, 90.0f, 0.2f);
  EXPECT_NEAR(full.last_azimuth_deg, 89.8f, 0.2f);
  // Column 0 starts at the cut: the pixel of column 0 holds an azimuth just past 90 deg.
  const int idx = full.image.index(0, 0, 0);
  EXPECT_NEAR(full.image.azimuth_deg[static_cast<std::size_t>(idx)], 90.0f, 0.2f);
}

TEST(ScanAssembler, Azimuth360EqualsZeroAndDoesNotCutTwice) {
  Rig rig(Stream{});
  // 359.8, 360.0 (the 36000 case), 0.2: one crossing only.
  const float az[] = {359.4f, 359.6f, 359.8f, 360.0f, 0.2f, 0.4f, 0.6f};
  int64_t t = 0;
  for (float a : az) {
    rig.assembler.begin_group(a, t);
    Return r;
    r.azimuth_deg = a >= 360.0f ? a - 360.0f : a;
    r.range_m = 5.0f;
    r.time_ns = t;
    rig.assembler.add(r);
    rig.assembler.end_packet(t);
    t += 55'296;
  }
  rig.assembler.flush(t);
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 2u);
  EXPECT_EQ(pub[0]->points, 3u);
  EXPECT_EQ(pub[1]->points, 4u);  // 0.0 (from 360.0), 0.2, 0.4, 0.6
}

TEST(ScanAssembler, DuplicatedPacketsNeitherSplitNorDoublePoints) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  for (int64_t p = 0; p < 2 * ppr + 5; ++p) {
    rig.stream.packet(rig.assembler, p);
    rig.stream.packet(rig.assembler, p);  // every packet twice
  }
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 2u);
  EXPECT_TRUE(pub[1]->complete);
  EXPECT_EQ(pub[1]->points, 1800u * 4u);
  EXPECT_GT(rig.assembler.counters().pixel_collisions, 0u);
}

TEST(ScanAssembler, OutOfOrderPacketFillsItsOwnColumns) {
  Rig in_order(Stream{});
  Rig swapped(Stream{});
  const int64_t ppr = packets_per_rotation(in_order.stream);
  in_order.stream.run(in_order.assembler, 0, 2 * ppr + 5);
  for (int64_t p = 0; p < 2 * ppr + 5; ++p) {
    const int64_t q = p == ppr + 40 ? ppr + 41 : (p == ppr + 41 ? ppr + 40 : p);
    swapped.stream.packet(swapped.assembler, q);
  }
  ASSERT_EQ(in_order.sink.published.size(), swapped.sink.published.size());
  const Scan& a = *in_order.sink.published[1];
  const Scan& b = *swapped.sink.published[1];
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(b.gaps, 0u);
  EXPECT_EQ(a.image.range_m, b.image.range_m);
  EXPECT_GT(swapped.assembler.counters().groups_backward, 0u);
}

TEST(ScanAssembler, LatePacketAfterTheMarginIsCountedAndItsNewRotationPartKept) {
  Rig rig(Stream{});
  // Packet 145 holds groups 1740..1751: the wrap lies between groups 1749 and 1750. It arrives after packet 146,
  // which took the stream 2.6 deg past the cut, beyond the 0.4 deg margin: rotation 0 is already out.
  for (int64_t p = 0; p < 310; ++p) {
    if (p == 145) continue;
    rig.stream.packet(rig.assembler, p);
    if (p == 146) rig.stream.packet(rig.assembler, 145);
  }
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 2u);
  EXPECT_EQ(pub[1]->sequence, pub[0]->sequence + 1);
  EXPECT_EQ(rig.assembler.counters().groups_late, 10u);
  EXPECT_EQ(pub[0]->points, static_cast<uint32_t>((1740 - 0) * 4));
  EXPECT_EQ(pub[1]->points, 1800u * 4u);  // groups 1750 and 1751 were placed although they came late
}

TEST(ScanAssembler, LatePacketWithinTheMarginReachesItsRotation) {
  Stream s;
  s.offsets = {5.0f, 0.0f, 0.0f, 0.0f};  // margin 5.4 deg
  Rig in_order(s);
  Rig late(s);
  in_order.stream.run(in_order.assembler, 0, 310);
  for (int64_t p = 0; p < 310; ++p) {
    if (p == 145) continue;
    late.stream.packet(late.assembler, p);
    if (p == 146) late.stream.packet(late.assembler, 145);
  }
  ASSERT_EQ(in_order.sink.published.size(), 2u);
  ASSERT_EQ(late.sink.published.size(), 2u);
  EXPECT_EQ(late.assembler.counters().groups_late, 0u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(late.sink.published[i]->points, in_order.sink.published[i]->points);
    EXPECT_EQ(late.sink.published[i]->image.range_m, in_order.sink.published[i]->image.range_m);
  }
}

TEST(ScanAssembler, LostPacketsShowAsGapsAndCoverage) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  const auto lost = [&](int64_t p) { return p == ppr + 10 || p == ppr + 11 || p == ppr + 12 || p == ppr + 50; };
  rig.stream.run(rig.assembler, 0, 2 * ppr + 5, lost);
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 2u);
  const Scan& s = *pub[1];
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.gaps, 2u);
  EXPECT_EQ(s.points, static_cast<uint32_t>((1800 - 4 * 12) * 4));
  EXPECT_EQ(s.expected_packets, 150u);
  EXPECT_EQ(s.received_packets, 146u);
  EXPECT_NEAR(s.coverage(), 146.0 / 150.0, 1e-9);
}

TEST(ScanAssembler, LossAcrossTheCutStillEndsTheRotationOnce) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  // Lose 6 packets on either side of the second wrap.
  const auto lost = [&](int64_t p) { return p >= 2 * ppr - 6 && p < 2 * ppr + 6; };
  rig.stream.run(rig.assembler, 0, 3 * ppr + 2, lost);
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 3u);
  EXPECT_TRUE(pub[1]->complete);
  EXPECT_TRUE(pub[2]->complete);
  EXPECT_EQ(pub[1]->gaps, 1u);  // trailing
  EXPECT_EQ(pub[2]->gaps, 1u);  // leading
  EXPECT_EQ(pub[2]->sequence, pub[1]->sequence + 1);
}

TEST(ScanAssembler, PauseOfSeveralRotationsSkipsThemWithoutMerging) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  rig.stream.run(rig.assembler, 0, ppr + 30);
  // The stream resumes 3 rotations and 20 packets later (time and azimuth both moved on).
  for (int64_t p = 4 * ppr + 50; p < 6 * ppr; ++p) rig.stream.packet(rig.assembler, p);
  auto& pub = rig.sink.published;
  ASSERT_GE(pub.size(), 3u);
  EXPECT_EQ(pub[1]->points, static_cast<uint32_t>(((ppr + 30) * 12 - 1750) * 4));  // only what it saw
  EXPECT_EQ(rig.assembler.counters().rotations_skipped, 2u);
  EXPECT_EQ(pub[2]->sequence, pub[1]->sequence + 3);
}

TEST(ScanAssembler, SensorTimeJumpWithSteadyAzimuthDoesNotCut) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  for (int64_t p = 0; p < 2 * ppr + 5; ++p) {
    rig.stream.packet(rig.assembler, p, p >= ppr + 70 ? 7'000'000'000 : 0);  // the clock leaps 7 s mid-rotation
  }
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 2u);
  EXPECT_TRUE(pub[1]->complete);
  EXPECT_EQ(pub[1]->points, 1800u * 4u);
}

TEST(ScanAssembler, SmallBackwardJitterDoesNotCut) {
  Rig rig(Stream{});
  int64_t t = 0;
  for (float a : {100.0f, 100.4f, 100.39f, 100.8f, 101.2f}) {
    rig.assembler.begin_group(a, t);
    Return r;
    r.azimuth_deg = a;
    r.range_m = 5.0f;
    r.time_ns = t;
    rig.assembler.add(r);
    rig.assembler.end_packet(t);
    t += 55'296;
  }
  rig.assembler.flush(t);
  ASSERT_EQ(rig.sink.published.size(), 1u);
  EXPECT_EQ(rig.sink.published[0]->points, 5u);
}

TEST(ScanAssembler, LaserOffsetsAcrossTheCutGoToTheRotationTheirAzimuthSays) {
  Stream s;
  s.offsets = {-5.0f, 5.0f, -1.3f, 0.0f};
  Rig rig(s);
  const int64_t ppr = packets_per_rotation(s);
  rig.stream.run(rig.assembler, 0, 3 * ppr + 5);
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 3u);
  for (int i = 1; i <= 2; ++i) {
    const Scan& scan = *pub[static_cast<std::size_t>(i)];
    EXPECT_TRUE(scan.complete);
    EXPECT_EQ(scan.points, 1800u * 4u) << i;  // every laser contributes exactly one rotation
    EXPECT_EQ(rig.assembler.counters().returns_late, 0u);
  }
  // The laser at +5 deg: its returns near 2..5 deg come from groups before the wrap, i.e. they are earlier in
  // time than the scan's first group, yet they belong to this scan; start_time is the earliest point.
  const Scan& scan = *pub[1];
  const int row = rig.geometry.laser_to_row[1];
  const int idx = scan.image.index(0, row, 10);  // 2 deg
  ASSERT_GT(scan.image.range_m[static_cast<std::size_t>(idx)], 0.0f);
  EXPECT_NEAR(scan.image.azimuth_deg[static_cast<std::size_t>(idx)], 2.0f, 0.2f);
  EXPECT_EQ(scan.start_time_ns + scan.image.time_offset_ns[static_cast<std::size_t>(idx)] >= scan.start_time_ns, true);
  int64_t min_t = INT64_MAX;
  for (std::size_t i = 0; i < scan.image.range_m.size(); ++i) {
    if (scan.image.range_m[i] > 0.0f) min_t = std::min<int64_t>(min_t, scan.image.time_offset_ns[i]);
  }
  EXPECT_EQ(min_t, 0);  // offsets are from the earliest point
}

TEST(ScanAssembler, TimeOffsetsAreFromTheScanStart) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  rig.stream.run(rig.assembler, 0, 2 * ppr + 5);
  const Scan& s = *rig.sink.published[1];
  // First group past the wrap: group index ceil((360-10)/0.2) = 1750; laser l fires l us later.
  const int64_t g = 1750;
  EXPECT_EQ(s.start_time_ns, rig.stream.group_time(g));
  EXPECT_EQ(s.end_time_ns, rig.stream.group_time(g + 1799) + 3000);
  const int row = rig.geometry.laser_to_row[3];
  const int idx = s.image.index(0, row, 0);
  EXPECT_EQ(s.image.time_offset_ns[static_cast<std::size_t>(idx)], 3000u);
}

TEST(ScanAssembler, NoFreeFrameDropsTheWholeRotation) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  rig.stream.run(rig.assembler, 0, ppr - 5);  // first partial rotation open
  rig.sink.refuse_next(1);                    // the next rotation gets no frame
  rig.stream.run(rig.assembler, ppr - 5, 3 * ppr + 5);
  auto& pub = rig.sink.published;
  EXPECT_EQ(rig.assembler.counters().scans_dropped_no_frame, 1u);
  ASSERT_EQ(pub.size(), 2u);
  EXPECT_EQ(pub[1]->sequence, pub[0]->sequence + 2);
  EXPECT_TRUE(pub[1]->complete);
  EXPECT_EQ(pub[1]->points, 1800u * 4u);
}

TEST(ScanAssembler, ImageOfAnotherShapeIsNeverWritten) {
  Stream s;
  const ImageGeometry g = make_geometry(four_lasers(), 1800, 1);
  const ImageGeometry other = make_geometry(four_lasers(), 900, 1);
  PoolSink sink(other, 4);
  ScanAssembler a(g, {}, sink);
  s.run(a, 0, 200);
  a.flush(0);
  EXPECT_GT(a.counters().frame_mismatch, 0u);
  for (Scan* scan : sink.published) EXPECT_EQ(scan->points, 0u);
}

TEST(ScanAssembler, SensorToVehicleTransformIsApplied) {
  AssemblerOptions o;
  Eigen::Isometry3f t = Eigen::Isometry3f::Identity();
  t.translation() = Eigen::Vector3f(1.0f, 0.0f, 2.0f);
  t.linear() = Eigen::AngleAxisf(static_cast<float>(M_PI / 2), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  o.sensor_to_vehicle = t;
  Rig rig(Stream{}, o);
  rig.stream.run(rig.assembler, 0, 10);
  rig.assembler.flush(0);
  const Scan& s = *rig.sink.published[0];
  EXPECT_EQ(s.frame, ScanFrame::kVehicle);
  for (std::size_t i = 0; i < s.image.range_m.size(); ++i) {
    if (s.image.range_m[i] <= 0.0f) continue;
    // (1, 2, 3) rotated 90 deg about z is (-2, 1, 3), then + (1, 0, 2).
    EXPECT_NEAR(s.image.x[i], -1.0f, 1e-5f);
    EXPECT_NEAR(s.image.y[i], 1.0f, 1e-5f);
    EXPECT_NEAR(s.image.z[i], 5.0f, 1e-5f);
  }
}

TEST(ScanAssembler, RowsAreTheElevationOrder) {
  Rig rig(Stream{});
  rig.stream.run(rig.assembler, 0, 10);
  rig.assembler.flush(0);
  const Scan& s = *rig.sink.published[0];
  // Lasers' ranges are 10 + id; elevations -1, 1, -2, 2 -> rows hold lasers 2, 0, 1, 3.
  const float expected[4] = {12.0f, 10.0f, 11.0f, 13.0f};
  for (int row = 0; row < 4; ++row) {
    const int idx = s.image.index(0, row, 60);  // 12 deg, inside the fed azimuths
    EXPECT_FLOAT_EQ(s.image.range_m[static_cast<std::size_t>(idx)], expected[row]) << row;
    EXPECT_EQ(s.image.row_laser[static_cast<std::size_t>(row)], rig.geometry.row_to_laser[static_cast<std::size_t>(row)]);
  }
}

TEST(ScanAssembler, LayerOutsideTheImageIsCountedNotWritten) {
  Rig rig(Stream{});
  rig.assembler.begin_group(10.0f, 0);
  Return r;
  r.azimuth_deg = 10.0f;
  r.range_m = 3.0f;
  r.layer = 1;  // the image has one layer
  rig.assembler.add(r);
  r.layer = 0;
  r.laser = 200;  // no such laser
  rig.assembler.add(r);
  r.laser = 0;
  r.azimuth_deg = NAN;
  rig.assembler.add(r);
  rig.assembler.end_packet(0);
  rig.assembler.begin_group(NAN, 0);
  rig.assembler.flush(0);
  EXPECT_EQ(rig.assembler.counters().returns_invalid, 3u);
  EXPECT_EQ(rig.assembler.counters().groups_invalid, 1u);
  ASSERT_EQ(rig.sink.published.size(), 1u);
  EXPECT_EQ(rig.sink.published[0]->points, 0u);
}

TEST(ScanAssembler, SpinOffNominalKeepsOrCountsEveryReturn) {
  for (float step : {360.0f / 1790.0f, 360.0f / 1810.0f}) {
    Stream s;
    s.step_deg = step;
    s.gpp = 10;
    Rig rig(s);
    const int64_t groups = s.groups_per_rotation();
    rig.stream.run(rig.assembler, 0, (3 * groups) / 10);
    ASSERT_GE(rig.sink.published.size(), 2u);
    const Scan& full = *rig.sink.published[1];
    if (groups <= 1800) {
      EXPECT_EQ(full.points, static_cast<uint32_t>(groups * 4)) << step;  // slower: all kept
    } else {
      EXPECT_LE(full.points, 1800u * 4u);  // faster: one return per pixel, the rest counted
      EXPECT_GE(full.points, static_cast<uint32_t>((1800 - 2) * 4));
      EXPECT_GT(rig.assembler.counters().pixel_collisions, 0u);
    }
  }
}

TEST(ScanAssembler, ExpectedPacketsFollowTheMeasuredSpinRate) {
  Stream s;
  s.step_deg = 0.4f;  // 1200 rpm on a 600 rpm geometry
  Rig rig(s);
  rig.stream.run(rig.assembler, 0, 200);
  ASSERT_GE(rig.sink.published.size(), 2u);
  EXPECT_EQ(rig.sink.published[1]->expected_packets, 75u);
  EXPECT_NEAR(rig.assembler.measured_step_deg(), 0.4, 1e-3);
  EXPECT_NEAR(rig.assembler.measured_rate_deg_per_s(), 0.4 / 55.296e-6, 1.0);
}

TEST(ScanAssembler, FlushPublishesTheRotationInProgressAsIncomplete) {
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  rig.stream.run(rig.assembler, 0, ppr + 20);
  rig.assembler.flush(42);
  auto& pub = rig.sink.published;
  ASSERT_EQ(pub.size(), 2u);
  EXPECT_FALSE(pub[1]->complete);
  EXPECT_EQ(pub[1]->completed_arrival_ns, 42);
  EXPECT_EQ(rig.assembler.counters().scans_incomplete, 2u);
  // After a flush the stream starts a new partial rotation with the next index.
  rig.stream.run(rig.assembler, ppr + 20, ppr + 30);
  rig.assembler.flush(43);
  ASSERT_EQ(pub.size(), 3u);
  EXPECT_EQ(pub[2]->sequence, pub[1]->sequence + 1);
}

TEST(ScanAssembler, NoHeapAllocationOnThePacketPath) {
  if (!DRIVABLE_COUNT_ALLOCATIONS) GTEST_SKIP() << "allocation counting is off under AddressSanitizer";
  Rig rig(Stream{});
  const int64_t ppr = packets_per_rotation(rig.stream);
  rig.stream.run(rig.assembler, 0, 3);  // warm-up
  const long before = g_allocations.load();
  for (int64_t p = 3; p < 3 * ppr; ++p) rig.stream.packet(rig.assembler, p);
  rig.assembler.flush(0);
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  EXPECT_GE(rig.sink.published.size(), 3u);
}

}  // namespace
}  // namespace drivable::drivers
