// Round trip per Velodyne model: known returns -> PacketEncoder -> real packets -> decoder -> assembler, and
// every pixel must come back as the return it was made from, within the distance resolution. The expected
// point is computed here from the spec's formulas (lidar-packets.md §2.1 "How per-laser calibration is
// applied", ROS frame §5.3), in double precision, independently of the decoder's float path.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include "drivers/registry/registry.h"
#include "drivers/velodyne/velodyne.h"
#include "drivers/velodyne/velodyne_models.h"
#include "test/drivers/common/pool_sink.h"
#include "test/support/group_returns.h"

namespace drivable::drivers {
namespace {

struct Case {
  const char* model;
  bool dual;
};

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  std::string n = info.param.model;
  for (char& c : n) {
    if (c == '-') c = '_';
  }
  return n + (info.param.dual ? "_dual" : "_single");
}

struct Truth {
  float strongest = 0.0f;  // metres, 0 = none
  float last = 0.0f;
  uint8_t strongest_intensity = 0;
  uint8_t last_intensity = 0;
};

// A unit calibration with the corrections the HDL-64E needs, so that they are exercised (§2.5 magnitudes).
Calibration calibration_for(const SensorModel& m) {
  Calibration c = m.nominal;
  if (m.lasers == 64) {
    for (int l = 0; l < 64; ++l) {
      LaserCalibration& lc = c.laser[static_cast<std::size_t>(l)];
      lc.distance_offset_m = 1.3f + 0.005f * static_cast<float>(l);
      lc.vert_offset_m = l < 32 ? 0.21f : 0.15f;
      lc.horiz_offset_m = l % 2 == 0 ? 0.026f : -0.026f;
    }
    c.nominal = false;
  }
  return c;
}

// The spec's point formula (ROS model, no two-point correction), REP-103 frame.
void expected_point(const LaserCalibration& lc, double range, double azimuth_deg, double& x, double& y, double& z) {
  const double w = lc.elevation_deg * std::numbers::pi / 180.0;
  const double a = azimuth_deg * std::numbers::pi / 180.0;
  const double xy = range * std::cos(w) - lc.vert_offset_m * std::sin(w);
  const double native_x = xy * std::sin(a) - lc.horiz_offset_m * std::cos(a);
  const double native_y = xy * std::cos(a) + lc.horiz_offset_m * std::sin(a);
  x = native_y;
  y = -native_x;
  z = range * std::sin(w) + lc.vert_offset_m * std::cos(w);
}

double wrapped_diff(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return d;
}

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, KnownReturnsComeBackWithinTheDistanceResolution) {
  const SensorModel* mp = find_model(GetParam().model);
  ASSERT_NE(mp, nullptr);
  const SensorModel& m = *mp;
  const velodyne::Facts& f = velodyne::facts(m);
  const bool dual = GetParam().dual;
  if (dual && !f.has_dual) GTEST_SKIP() << m.id << " has no dual-return mode";
  const Calibration cal = calibration_for(m);

  // A step that is a whole number of 0.01 deg per column, near 600 rpm, so block azimuths are exact.
  const double col_step = std::ceil(f.column_period_us() * 0.0036 * 100.0) / 100.0;
  const double group_step = col_step / f.groups_per_block;
  const auto group_ns = static_cast<int64_t>(std::llround(f.group_period_us * 1000.0));
  const int per_packet = (dual ? f.columns_dual() : f.columns_single()) * f.groups_per_block;
  const int groups = static_cast<int>(std::lround(1.3 * 360.0 / group_step)) / per_packet * per_packet;
  const int64_t t0 = 1'700'000'000'000'000'000LL;
  const double start_deg = 350.0;  // crosses the wrap early

  std::vector<std::vector<Truth>> truth(static_cast<std::size_t>(groups),
                                        std::vector<Truth>(static_cast<std::size_t>(m.lasers)));
  auto encoder = make_velodyne_encoder(m, cal, dual);
  std::vector<EncodedPacket> packets;
  std::vector<float> r1(static_cast<std::size_t>(m.lasers)), r2(r1.size());
  std::vector<uint8_t> i1(r1.size()), i2(r1.size());
  for (int g = 0; g < groups; ++g) {
    for (int l = 0; l < m.lasers; ++l) {
      const auto li = static_cast<std::size_t>(l);
      Truth& t = truth[static_cast<std::size_t>(g)][li];
      const bool none = (g + l) % 7 == 0;
      t.strongest = none ? 0.0f : 3.0f + 0.41f * static_cast<float>(l % 40) + 0.013f * static_cast<float>(g % 97);
      t.strongest_intensity = static_cast<uint8_t>((g * 3 + l) % 256);
      if (dual) {
        if ((g + l) % 5 == 0) {
          t.last = t.strongest + 2.5f;  // a farther, weaker second return
          t.last_intensity = static_cast<uint8_t>(t.strongest_intensity / 2);
        } else if ((g + 2 * l) % 13 == 3 && !none) {
          t.last = t.strongest + 1.0f;  // only the last return detected in the strongest block's slot
          t.last_intensity = 9;
          t.strongest = 0.0f;
        } else {
          t.last = t.strongest;  // one return: both blocks carry it
          t.last_intensity = t.strongest_intensity;
        }
      }
      r1[li] = t.strongest;
      i1[li] = t.strongest_intensity;
      r2[li] = t.last;
      i2[li] = t.last_intensity;
    }
    const auto azimuth_deg = static_cast<float>(std::fmod(start_deg + g * group_step, 360.0));
    encoder->add_group(test::group_returns(azimuth_deg, t0 + g * group_ns, {r1, i1}, {r2, i2}, dual), packets);
  }
  encoder->finish(packets);
  ASSERT_EQ(static_cast<int>(packets.size()), groups / per_packet);

  DecoderOptions opt;
  opt.dual_layers = dual;
  auto decoder = make_velodyne_decoder(m, cal, opt);
  const ImageGeometry geometry = make_geometry(cal, m.columns_at(600.0), dual ? 2 : 1);
  testing::PoolSink sink(geometry, 6);
  ScanAssembler assembler(geometry, {}, sink);
  for (const EncodedPacket& p : packets) {
    ASSERT_EQ(p.payload.size(), 1206u);
    ASSERT_EQ(decoder->decode(p.payload, p.time_ns, assembler), PacketError::kNone);
  }
  assembler.flush(0);
  EXPECT_EQ(decoder->return_mode(), dual ? ReturnMode::kDual : ReturnMode::kStrongest);
  EXPECT_EQ(assembler.counters().pixel_collisions, 0u);
  EXPECT_EQ(assembler.counters().returns_late, 0u);

  // Every pixel against the return it was made from.
  const double lsb = m.distance_unit_m;
  long pixels = 0, bad = 0;
  for (const Scan* s : sink.published) {
    const RangeImage& im = s->image;
    for (int layer = 0; layer < im.layers; ++layer) {
      for (int row = 0; row < im.rows; ++row) {
        const int laser = im.row_laser[static_cast<std::size_t>(row)];
        const LaserCalibration& lc = cal.laser[static_cast<std::size_t>(laser)];
        const auto firing_ns = static_cast<int64_t>(std::llround(lc.firing_offset_us * 1000.0));
        for (int col = 0; col < im.cols; ++col) {
          const auto i = static_cast<std::size_t>(im.index(layer, row, col));
          if (!im.has_return(static_cast<int>(i))) continue;
          ++pixels;
          const int64_t t = s->start_time_ns + im.time_offset_ns[i];
          const int64_t g = (t - t0 - firing_ns) / group_ns;
          ASSERT_EQ(t - t0 - firing_ns, g * group_ns) << "time off the firing grid";
          ASSERT_GE(g, 0);
          ASSERT_LT(g, groups);
          const Truth& tr = truth[static_cast<std::size_t>(g)][static_cast<std::size_t>(laser)];
          float want = 0.0f;
          uint8_t want_intensity = 0;
          uint8_t want_index = 0;
          if (layer == 0) {
            const bool s_present = tr.strongest > 0.0f;
            want = s_present ? tr.strongest : tr.last;
            want_intensity = s_present ? tr.strongest_intensity : tr.last_intensity;
            want_index = s_present ? 0 : 1;
          } else {
            want = tr.last;
            want_intensity = tr.last_intensity;
            want_index = 1;
          }
          const double az = start_deg + static_cast<double>(g) * group_step +
                            group_step * lc.firing_offset_us / f.group_period_us + lc.azimuth_offset_deg;
          double ex = 0, ey = 0, ez = 0;
          expected_point(lc, want, az, ex, ey, ez);
          const double tol = lsb + want * 4e-5;  // LSB plus a 0.002 deg azimuth budget
          const bool ok = std::fabs(im.range_m[i] - want) <= lsb / 2 + 1e-4 && im.intensity[i] == want_intensity &&
                          im.return_index[i] == want_index && std::fabs(wrapped_diff(im.azimuth_deg[i], az)) < 0.002 &&
                          std::fabs(im.x[i] - ex) <= tol && std::fabs(im.y[i] - ey) <= tol &&
                          std::fabs(im.z[i] - ez) <= tol;
          if (!ok && ++bad <= 5) {
            ADD_FAILURE() << m.id << " group " << g << " laser " << laser << " layer " << layer << ": range "
                          << im.range_m[i] << " want " << want << ", az " << im.azimuth_deg[i] << " want "
                          << std::fmod(az + 720.0, 360.0) << ", xyz " << im.x[i] << " " << im.y[i] << " " << im.z[i]
                          << " want " << ex << " " << ey << " " << ez;
          }
        }
      }
    }
  }
  // Every truth return is somewhere: count what the truth says should be in the images.
  long want_pixels = 0;
  for (const auto& group : truth) {
    for (const Truth& t : group) {
      const bool s_present = t.strongest > 0.0f;
      if (s_present || t.last > 0.0f) ++want_pixels;
      if (dual && s_present && t.last > 0.0f && t.last != t.strongest) ++want_pixels;
    }
  }
  EXPECT_EQ(bad, 0);
  EXPECT_EQ(pixels, want_pixels);
  EXPECT_EQ(static_cast<long>(decoder->counters().points), want_pixels);
}

INSTANTIATE_TEST_SUITE_P(
    Velodyne, RoundTrip,
    ::testing::Values(Case{"vlp16", false}, Case{"vlp16", true}, Case{"vlp16-hires", false},
                      Case{"vlp16-hires", true}, Case{"vlp32c", false}, Case{"vlp32c", true},
                      Case{"hdl32e", false}, Case{"hdl32e", true}, Case{"hdl64e-s2", false},
                      Case{"hdl64e-s3", false}, Case{"hdl64e-s3", true}, Case{"vls128", false},
                      Case{"vls128", true}),
    case_name);

// Sensor time policy: the point time comes from the packet's microseconds past the hour, placed in the host's
// hour; the host receive time may lag by milliseconds or sit across the hour boundary.
TEST(VelodyneTime, SensorTimeIsTheHourOfTheHostPlusMicrosecondsPastTheHour) {
  for (const char* id : {"vlp16", "vls128"}) {
    const SensorModel& m = *find_model(id);
    const velodyne::Facts& f = velodyne::facts(m);
    auto encoder = make_velodyne_encoder(m, m.nominal, false);
    std::vector<EncodedPacket> packets;
    std::vector<float> r(static_cast<std::size_t>(m.lasers), 10.0f);
    std::vector<uint8_t> in(r.size(), 7);
    const int64_t hour = 3'600'000'000'000LL;
    const int64_t t0 = 400'000 * hour - 2'000'000;  // 2 ms before a top of the hour
    const auto gns = static_cast<int64_t>(std::llround(f.group_period_us * 1000.0));
    for (int g = 0; g < m.groups_per_packet * 4; ++g) {
      GroupReturns gr;
      gr.azimuth_deg = static_cast<float>(g) * 0.2f;
      gr.time_ns = t0 + g * gns;
      gr.range_m = r;
      gr.intensity = in;
      encoder->add_group(gr, packets);
    }
    DecoderOptions opt;
    opt.sensor_time = true;
    auto decoder = make_velodyne_decoder(m, m.nominal, opt);
    const ImageGeometry geometry = make_geometry(m.nominal, m.columns_at(600), 1);
    testing::PoolSink sink(geometry, 4);
    ScanAssembler assembler(geometry, {}, sink);
    for (const auto& p : packets) {
      // The host receives 3 ms later, i.e. in the next hour for the first packets.
      ASSERT_EQ(decoder->decode(p.payload, p.time_ns + 3'000'000, assembler), PacketError::kNone);
    }
    assembler.flush(0);
    ASSERT_EQ(sink.published.size(), 1u);
    // The earliest point is the first laser of the first group: t0 to within the 1 us of the field.
    EXPECT_NEAR(static_cast<double>(sink.published[0]->start_time_ns - t0), 0.0, 1000.0) << id;
    EXPECT_EQ(decoder->counters().time_jumps, 0u);
    EXPECT_EQ(decoder->counters().time_stalls, 0u);
  }
}

}  // namespace
}  // namespace drivable::drivers
