// Test helpers shared by the RoboSense and Leishen family tests (round trip, malformed input, calibration).
// Header-only: every *_test.cc is its own executable. Builds on test/drivers/robosense/decoder_test_support.h
// (Recorder, FramePool, Scene).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "drivers/common/decoder.h"
#include "drivers/common/encoder.h"
#include "drivers/common/scan_assembler.h"
#include "drivers/common/sensor_model.h"
#include "test/drivers/robosense/decoder_test_support.h"

namespace drivable::drivers::test_support {

// The model `id` of a family's list; throws (failing the test) when there is none.
inline const SensorModel& model_in(std::span<const SensorModel* const> models, std::string_view id) {
  for (const SensorModel* m : models) {
    if (m->id == id) return *m;
  }
  throw std::runtime_error("no model " + std::string(id));
}

// One parameter of a per-model suite.
struct ModelCase {
  std::string model;
  bool dual = false;
};

// Every model, single and dual return.
inline std::vector<ModelCase> all_model_cases(std::span<const SensorModel* const> models) {
  std::vector<ModelCase> cases;
  for (const SensorModel* m : models) {
    cases.push_back({std::string(m->id), false});
    cases.push_back({std::string(m->id), true});
  }
  return cases;
}

// "rs-helios", dual -> "rs_helios_dual" (gtest names allow no '-').
inline std::string model_case_name(const ::testing::TestParamInfo<ModelCase>& info) {
  std::string name = info.param.model + (info.param.dual ? "_dual" : "_single");
  for (char& c : name) {
    if (c == '-') c = '_';
  }
  return name;
}

// A scene of `rotations_x100` hundredths of a rotation at 600 rpm, one group per firing period of `m`.
inline Scene scene_at_600rpm(const SensorModel& m, int rotations_x100) {
  Scene s;
  s.lasers = m.lasers;
  s.period_us = m.group_period_us;
  s.step_deg = 360.0 * 600.0 / 60.0 * m.group_period_us * 1e-6;
  s.groups = static_cast<int>(360.0 / s.step_deg * rotations_x100 / 100.0);
  s.max_range_m = m.max_range_m;
  return s;
}

// Four packets' worth of groups of `m` from 10 degrees on, `step_deg` apart: valid input to break on purpose.
inline Scene scene_of_four_packets(const SensorModel& m, double step_deg) {
  Scene s;
  s.lasers = m.lasers;
  s.period_us = m.group_period_us;
  s.step_deg = step_deg;
  s.start_deg = 10.0;
  s.groups = m.groups_per_packet * 4;
  s.max_range_m = m.max_range_m;
  return s;
}

// a - b in degrees, wrapped to [-180, 180].
inline double wrap_diff_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return d;
}

// How many packets a family loop (RoboSenseCore, LeishenCore) rejected with `e`.
template <class Core>
uint64_t rejected(const Core& core, PacketError e) {
  return core.counters().rejected[static_cast<std::size_t>(e)];
}

// Decodes `payload` into `rec` expecting `want`; a rejected packet must leave the sink untouched.
template <class Core>
void expect_decode(Core& core, Recorder& rec, const std::vector<uint8_t>& payload, int64_t host_time_ns,
                   PacketError want) {
  rec.clear();
  EXPECT_EQ(core.decode(payload, host_time_ns, rec), want);
  if (want != PacketError::kNone) {
    EXPECT_TRUE(rec.groups.empty());
    EXPECT_TRUE(rec.returns.empty());
    EXPECT_EQ(rec.packets, 0);
  }
}

// Damages packets in a repeatable way: bytes from a linear congruential sequence (the Numerical Recipes constants),
// the same for the same seed on every platform.
class PacketGarbler {
 public:
  explicit PacketGarbler(uint32_t seed) : state_(seed) {}
  uint8_t next() {
    state_ = state_ * 1664525u + 1013904223u;
    return static_cast<uint8_t>(state_ >> 24);
  }
  // Overwrites `count` bytes of `p` (non-empty), each at a drawn position with a drawn value.
  void garble(std::vector<uint8_t>& p, int count) {
    for (int j = 0; j < count; ++j) p[next() * p.size() / 256] = next();
  }

 private:
  uint32_t state_;
};

// What a family loop may emit from any input: lasers of the model and azimuths in [0, 360).
inline void expect_plausible_returns(const Recorder& rec, const SensorModel& m) {
  for (const Return& ret : rec.returns) {
    ASSERT_LT(ret.laser, m.lasers);
    ASSERT_GE(ret.azimuth_deg, 0.0f);
    ASSERT_LT(ret.azimuth_deg, 360.0f);
  }
}

// The fixture of the malformed-input suites: a family loop (RoboSenseCore, LeishenCore) of one model with the
// nominal calibration and default options, its encoded packets ([1], good_, a valid data packet) and expect(),
// which decodes at `host_time_ns` as expect_decode does.
template <class Core>
class FamilyMalformed : public ::testing::Test {
 protected:
  FamilyMalformed(const SensorModel& model, std::vector<EncodedPacket> packets, int64_t host_time_ns)
      : model_(model),
        core_(model_, model_.nominal, {}),
        packets_(std::move(packets)),
        good_(packets_[1].payload),
        host_time_ns_(host_time_ns) {}
  void expect(const std::vector<uint8_t>& payload, PacketError want) {
    expect_decode(core_, rec_, payload, host_time_ns_, want);
  }
  const SensorModel& model_;
  Core core_;
  Recorder rec_;
  std::vector<EncodedPacket> packets_;
  std::vector<uint8_t> good_;

 private:
  int64_t host_time_ns_;
};

// Feeds `packets` (aux ones to decode_aux) to `decoder` and `assembler`, each arriving `delay_ns` after its
// first group, asserting every one decodes; then flushes. `host_ns` holds the last arrival time.
inline void decode_all(Decoder& decoder, ScanAssembler& assembler, const SensorModel& m,
                       const std::vector<EncodedPacket>& packets, int64_t delay_ns, int64_t& host_ns) {
  for (const auto& p : packets) {
    host_ns = p.time_ns + delay_ns;
    const PacketError e =
        p.port == m.aux_port ? decoder.decode_aux(p.payload, host_ns) : decoder.decode(p.payload, host_ns, assembler);
    ASSERT_EQ(e, PacketError::kNone);
  }
  assembler.flush(host_ns);
}

// What a ScanAssembler behind `decoder` published for `packets` (decode_all with that delay), the scans copied.
struct Assembled {
  std::vector<Scan> published;
  AssemblerCounters counters;
};

// decode_all into a fresh assembler of one layer (two when dual) sized for 600 rpm, with three frames.
inline void assemble_all(Decoder& decoder, const SensorModel& m, const std::vector<EncodedPacket>& packets, bool dual,
                         int64_t delay_ns, int64_t host_ns, Assembled& out) {
  const ImageGeometry geometry = make_geometry(decoder.calibration(), m.columns_at(600.0), dual ? 2 : 1);
  FramePool pool(geometry, 3);
  AssemblerOptions ao;
  ao.groups_per_packet = m.groups_per_packet;
  ScanAssembler assembler(geometry, ao, pool);
  ASSERT_NO_FATAL_FAILURE(decode_all(decoder, assembler, m, packets, delay_ns, host_ns));
  out.published = std::move(pool.published);
  out.counters = assembler.counters();
}

// A scene of 1.3 rotations starting 60 degrees before the cut (scene_at_600rpm(m, 130), start 300 deg) comes out as
// a partial rotation, a full one and a partial one; the full one holds a rotation's share of the decoded points
// (within 2 %) and under 0.5 % of them collided in a pixel.
inline void expect_partial_full_partial(const Assembled& a, uint64_t decoded_points) {
  ASSERT_EQ(a.published.size(), 3u);
  EXPECT_FALSE(a.published[0].complete);
  EXPECT_TRUE(a.published[1].complete);
  EXPECT_FALSE(a.published[2].complete);
  EXPECT_LT(static_cast<double>(a.counters.pixel_collisions), 0.005 * static_cast<double>(decoded_points));
  const double per_rotation = static_cast<double>(decoded_points) * 100.0 / 130.0;
  EXPECT_NEAR(static_cast<double>(a.published[1].points), per_rotation, 0.02 * per_rotation);
}

// Every 7th column of layer 0: a stored point's elevation, asin((z - lens_z_m) / range), is its row's within
// 0.05 deg. Returns the points checked.
inline int check_row_elevations(const RangeImage& im, float lens_z_m) {
  int checked = 0;
  for (int row = 0; row < im.rows; ++row) {
    for (int col = 0; col < im.cols; col += 7) {
      const int i = im.index(0, row, col);
      if (!im.has_return(i)) continue;
      const auto u = static_cast<std::size_t>(i);
      const double elevation = std::asin((im.z[u] - lens_z_m) / im.range_m[u]) * 180.0 / std::numbers::pi;
      EXPECT_NEAR(elevation, im.row_elevation_deg[static_cast<std::size_t>(row)], 0.05);
      ++checked;
    }
  }
  return checked;
}

}  // namespace drivable::drivers::test_support
