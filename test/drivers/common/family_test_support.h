// Test helpers shared by the RoboSense and Leishen family tests (round trip, malformed input, calibration).
// Header-only: every *_test.cc is its own executable. Builds on test/drivers/robosense/decoder_test_support.h
// (Recorder, FramePool, Scene).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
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

}  // namespace drivable::drivers::test_support
