// Round trip per RoboSense model: known returns -> RoboSense encoder -> family loop / decoder + ScanAssembler.
// Ranges must come back within half the distance resolution, azimuths within the 0.01 deg packet resolution
// (plus interpolation), times within the 1 us header resolution.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_core.h"
#include "drivers/robosense/robosense_layout.h"
#include "test/drivers/common/family_test_support.h"
#include "test/drivers/robosense/decoder_test_support.h"

namespace drivable::drivers {
namespace {

using test_support::ModelCase;
using test_support::Recorder;
using test_support::Scene;
using test_support::model_case_name;
using test_support::scene_at_600rpm;
using test_support::wrap_diff_deg;

const SensorModel& model_named(std::string_view id) { return test_support::model_in(robosense_models(), id); }

class RoboSenseRoundTrip : public ::testing::TestWithParam<ModelCase> {};

TEST_P(RoboSenseRoundTrip, ReturnsComeBackExactlyWithinResolution) {
  const SensorModel& m = model_named(GetParam().model);
  const bool dual = GetParam().dual;
  const RsLayout& layout = robosense_layout(m);
  Scene scene = scene_at_600rpm(m, 30);  // a third of a rotation across the 360 -> 0 wrap
  scene.start_deg = 330.0;
  auto encoder = make_robosense_encoder(m, m.nominal, dual);
  const auto packets = scene.encode(*encoder, dual, /*with_aux=*/true);
  ASSERT_GT(packets.size(), 2u);

  DecoderOptions options;
  options.sensor_time = true;
  options.dual_layers = true;
  RoboSenseCore core(m, m.nominal, options);
  Recorder rec;
  for (const auto& p : packets) {
    const PacketError e =
        p.port == m.aux_port ? core.decode_difop(p.payload) : core.decode(p.payload, p.time_ns + 1'000'000, rec);
    ASSERT_EQ(e, PacketError::kNone) << to_string(e);
  }
  EXPECT_EQ(core.return_mode(), dual ? ReturnMode::kDual : ReturnMode::kStrongest);

  const std::size_t expected = scene.returns_held(dual);
  ASSERT_EQ(rec.returns.size(), expected);
  EXPECT_EQ(core.counters().points, expected);

  EXPECT_FALSE(core.calibration().nominal);
  EXPECT_EQ(core.calibration().source, "difop");
  for (int l = 0; l < m.lasers; ++l) {
    const auto i = static_cast<std::size_t>(l);
    EXPECT_NEAR(core.calibration().laser[i].elevation_deg, m.nominal.laser[i].elevation_deg, 0.0051);
    EXPECT_NEAR(core.calibration().laser[i].azimuth_offset_deg, m.nominal.laser[i].azimuth_offset_deg, 0.0051);
  }
  const double unit = layout.distance_unit_m;
  const double deg_per_us = scene.step_deg / scene.period_us;
  const float rx = m.nominal.optical_centre_offset_m;
  for (const Return& r : rec.returns) {
    ASSERT_LT(r.laser, m.lasers);
    // Angles as the DIFOP carried them (the sensor's table), checked against the nominal one below.
    const LaserCalibration& cal = core.calibration().laser[r.laser];
    const double firing_us = layout.firing_us[r.laser];
    const int g = scene.group_at(r.time_ns, firing_us);
    ASSERT_GE(g, 0);
    ASSERT_LT(g, scene.groups);
    EXPECT_NEAR(static_cast<double>(r.time_ns - scene.time_of(g)) * 1e-3, firing_us, 1.0);
    const float want = scene.range_in_layer(g, r.laser, r.layer);
    EXPECT_NEAR(r.range_m, want, unit / 2 + 1e-4) << "group " << g << " laser " << r.laser;
    EXPECT_EQ(r.intensity, scene.intensity_in_layer(g, r.laser, r.layer));
    const double raw_az = scene.azimuth_of(g) + deg_per_us * firing_us;
    const double final_az = raw_az + cal.azimuth_offset_deg;
    EXPECT_NEAR(wrap_diff_deg(r.azimuth_deg, final_az), 0.0, 0.03) << "group " << g << " laser " << r.laser;
    // Spec §3.1: x = d cos(w) cos(a) + RX cos(a_raw), y = -d cos(w) sin(a) - RX sin(a_raw), z = d sin(w) + RZ.
    const double w = cal.elevation_deg * std::numbers::pi / 180.0;
    const double a = final_az * std::numbers::pi / 180.0;
    const double ar = raw_az * std::numbers::pi / 180.0;
    const double tol = want * 0.035 * std::numbers::pi / 180.0 + 0.005;
    EXPECT_NEAR(r.x, want * std::cos(w) * std::cos(a) + rx * std::cos(ar), tol);
    EXPECT_NEAR(r.y, -want * std::cos(w) * std::sin(a) - rx * std::sin(ar), tol);
    EXPECT_NEAR(r.z, want * std::sin(w) + layout.lens_rz_m, 0.005);
  }
}

TEST_P(RoboSenseRoundTrip, AssemblesOneRotationPerWrapWithRowsByElevation) {
  const SensorModel& m = model_named(GetParam().model);
  const bool dual = GetParam().dual;
  Scene scene = scene_at_600rpm(m, 130);
  scene.start_deg = 300.0;  // a partial rotation, a full one, a partial one
  auto encoder = make_robosense_encoder(m, m.nominal, dual);
  const auto packets = scene.encode(*encoder, dual, true);

  DecoderOptions options;
  options.dual_layers = dual;
  auto decoder = make_robosense_decoder(m, m.nominal, options);
  test_support::Assembled out;
  ASSERT_NO_FATAL_FAILURE(test_support::assemble_all(*decoder, m, packets, dual, 700'000, scene.t0_ns, out));
  ASSERT_NO_FATAL_FAILURE(test_support::expect_partial_full_partial(out, decoder->counters().points));
  uint64_t stored = 0;
  for (const Scan& s : out.published) stored += s.points;
  const auto& ac = out.counters;
  EXPECT_EQ(stored + ac.pixel_collisions + ac.returns_late + ac.returns_invalid, decoder->counters().points);

  // Rows by ascending elevation, and each stored point's elevation is its row's.
  const RangeImage& im = out.published[1].image;
  for (int row = 1; row < im.rows; ++row) {
    EXPECT_LE(im.row_elevation_deg[static_cast<std::size_t>(row - 1)],
              im.row_elevation_deg[static_cast<std::size_t>(row)]);
  }
  EXPECT_GT(test_support::check_row_elevations(im, robosense_layout(m).lens_rz_m), 100);
}

// Dual mode: layer 0 is the strongest return unless prefer_last; without dual_layers the other one is dropped.
TEST(RoboSenseDual, LayerChoiceFollowsTheOptions) {
  for (const std::string id : {"rs16", "rs32", "rs-ruby"}) {
    const SensorModel& m = model_named(id);
    Scene scene = scene_at_600rpm(m, 5);
    auto encoder = make_robosense_encoder(m, m.nominal, true);
    const auto packets = scene.encode(*encoder, true, true);
    for (const bool prefer_last : {false, true}) {
      DecoderOptions options;
      options.prefer_last = prefer_last;
      options.sensor_time = true;
      RoboSenseCore core(m, m.nominal, options);  // dual_layers = false
      Recorder rec;
      for (const auto& p : packets) {
        if (p.port == m.aux_port)
          ASSERT_EQ(core.decode_difop(p.payload), PacketError::kNone);
        else
          ASSERT_EQ(core.decode(p.payload, p.time_ns, rec), PacketError::kNone);
      }
      ASSERT_FALSE(rec.returns.empty());
      for (const Return& r : rec.returns) {
        ASSERT_EQ(r.layer, 0);
        const int g = scene.group_at(r.time_ns, robosense_layout(m).firing_us[r.laser]);
        const float want = prefer_last ? scene.second_range_of(g, r.laser) : scene.range_of(g, r.laser);
        ASSERT_NEAR(r.range_m, want, m.distance_unit_m) << id << " group " << g;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllModels, RoboSenseRoundTrip,
                         ::testing::ValuesIn(test_support::all_model_cases(robosense_models())), model_case_name);

TEST(RoboSenseModels, SixModelsWithTheFixedIdentifiers) {
  std::vector<std::string> ids;
  for (const SensorModel* m : robosense_models()) {
    ids.emplace_back(m->id);
    EXPECT_EQ(m->family, Family::kRoboSense);
    EXPECT_EQ(m->nominal.lasers, m->lasers);
    EXPECT_EQ(m->data_port, 6699);
    EXPECT_EQ(m->aux_port, 7788);
    EXPECT_TRUE(m->nominal.nominal);
  }
  EXPECT_EQ(ids, (std::vector<std::string>{"rs16", "rs32", "rs-helios", "rs-helios-16p", "rs-ruby", "rs-bpearl"}));
}

}  // namespace
}  // namespace drivable::drivers
