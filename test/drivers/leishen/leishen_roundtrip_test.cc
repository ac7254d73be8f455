// Round trip per Leishen model: known returns -> Leishen encoder -> family loop / decoder + ScanAssembler.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_core.h"
#include "drivers/leishen/leishen_layout.h"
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

const SensorModel& model_named(std::string_view id) { return test_support::model_in(leishen_models(), id); }

class LeishenRoundTrip : public ::testing::TestWithParam<ModelCase> {};

TEST_P(LeishenRoundTrip, ReturnsComeBackExactlyWithinResolution) {
  const SensorModel& m = model_named(GetParam().model);
  const bool dual = GetParam().dual;
  const LsLayout& layout = leishen_layout(m);
  Scene scene = scene_at_600rpm(m, 30);  // a third of a rotation across the 360 -> 0 wrap
  scene.start_deg = 330.0;
  auto encoder = make_leishen_encoder(m, m.nominal, dual);
  const auto packets = scene.encode(*encoder, dual, true);

  DecoderOptions options;
  options.sensor_time = true;
  options.dual_layers = true;
  LeishenCore core(m, m.nominal, options);
  Recorder rec;
  for (const auto& p : packets) {
    const int64_t host = p.time_ns + 300'000;
    const PacketError e = p.port == m.aux_port ? core.decode_difop(p.payload, host) : core.decode(p.payload, host, rec);
    ASSERT_EQ(e, PacketError::kNone) << to_string(e);
  }
  EXPECT_EQ(core.return_mode(), dual ? ReturnMode::kDual : ReturnMode::kStrongest);
  EXPECT_EQ(core.calibration().nominal, !layout.difop_angles);  // V3.0 takes its angles from the DIFOP

  ASSERT_EQ(rec.returns.size(), scene.returns_held(dual));

  const double deg_per_us = scene.step_deg / scene.period_us;
  const double theta0 = layout.lens_theta0_deg * std::numbers::pi / 180.0;
  for (const Return& r : rec.returns) {
    ASSERT_LT(r.laser, m.lasers);
    const LaserCalibration& cal = m.nominal.laser[r.laser];
    const double firing_us = cal.firing_offset_us;
    const int g = scene.group_at(r.time_ns, firing_us);
    ASSERT_GE(g, 0);
    ASSERT_LT(g, scene.groups);
    // V3.0 carries microseconds, V4.0 nanoseconds.
    EXPECT_NEAR(static_cast<double>(r.time_ns - scene.time_of(g)) * 1e-3, firing_us, layout.v4 ? 0.01 : 1.0);
    const float want = scene.range_in_layer(g, r.laser, r.layer);
    EXPECT_NEAR(r.range_m, want, m.distance_unit_m / 2 + 1e-4) << "group " << g << " laser " << r.laser;
    EXPECT_EQ(r.intensity, scene.intensity_in_layer(g, r.laser, r.layer));
    const double az = scene.azimuth_of(g) + deg_per_us * firing_us + cal.azimuth_offset_deg;
    EXPECT_NEAR(wrap_diff_deg(r.azimuth_deg, az), 0.0, 0.03) << "group " << g << " laser " << r.laser;
    // Spec §4.5 (LS2 X-forward): x = d cos(w) cos(t) + R cos(t0 - t), y = -d cos(w) sin(t) + R sin(t0 - t).
    const double w = cal.elevation_deg * std::numbers::pi / 180.0;
    const double t = az * std::numbers::pi / 180.0;
    const double tol = want * 0.035 * std::numbers::pi / 180.0 + 0.005;
    EXPECT_NEAR(r.x, want * std::cos(w) * std::cos(t) + layout.lens_r_m * std::cos(theta0 - t), tol);
    EXPECT_NEAR(r.y, -want * std::cos(w) * std::sin(t) + layout.lens_r_m * std::sin(theta0 - t), tol);
    EXPECT_NEAR(r.z, want * std::sin(w), 0.005);
  }
}

TEST_P(LeishenRoundTrip, AssemblesOneRotationPerWrapWithRowsByElevation) {
  const SensorModel& m = model_named(GetParam().model);
  const bool dual = GetParam().dual;
  Scene scene = scene_at_600rpm(m, 130);
  scene.start_deg = 300.0;  // a partial rotation, a full one, a partial one
  auto encoder = make_leishen_encoder(m, m.nominal, dual);
  const auto packets = scene.encode(*encoder, dual, true);

  DecoderOptions options;
  options.dual_layers = dual;
  auto decoder = make_leishen_decoder(m, m.nominal, options);
  test_support::Assembled out;
  ASSERT_NO_FATAL_FAILURE(test_support::assemble_all(*decoder, m, packets, dual, 600'000, 0, out));
  ASSERT_NO_FATAL_FAILURE(test_support::expect_partial_full_partial(out, decoder->counters().points));
  const RangeImage& im = out.published[1].image;
  for (int row = 1; row < im.rows; ++row) {
    EXPECT_LT(im.row_elevation_deg[static_cast<std::size_t>(row - 1)],
              im.row_elevation_deg[static_cast<std::size_t>(row)]);
  }
  EXPECT_GT(test_support::check_row_elevations(im, 0.0f), 100);
}

INSTANTIATE_TEST_SUITE_P(AllModels, LeishenRoundTrip,
                         ::testing::ValuesIn(test_support::all_model_cases(leishen_models())), model_case_name);

TEST(LeishenModels, FiveModelsWithTheFixedIdentifiersAndRowsFromTheSpec) {
  std::vector<std::string> ids;
  for (const SensorModel* m : leishen_models()) {
    ids.emplace_back(m->id);
    EXPECT_EQ(m->family, Family::kLeishen);
    EXPECT_EQ(m->data_port, 2368);
    EXPECT_EQ(m->aux_port, 2369);
  }
  EXPECT_EQ(ids, (std::vector<std::string>{"c16-v3", "c16-v4", "c32-v3", "c32-v4", "c32w"}));
  // Spec §4.6 row column for C16 V4.0 (laser id -> row) and C32 V4.0 samples.
  const ImageGeometry c16 = make_geometry(model_named("c16-v4").nominal, 2000, 1);
  const std::array<int, 16> c16_rows = {0, 8, 1, 9, 2, 10, 3, 11, 4, 12, 5, 13, 6, 14, 7, 15};
  for (int k = 0; k < 16; ++k)
    EXPECT_EQ(c16.laser_to_row[static_cast<std::size_t>(k)], c16_rows[static_cast<std::size_t>(k)]);
  const ImageGeometry c32 = make_geometry(model_named("c32-v4").nominal, 2000, 1);
  EXPECT_EQ(c32.laser_to_row[1], 8);
  EXPECT_EQ(c32.laser_to_row[4], 1);
  EXPECT_EQ(c32.laser_to_row[31], 31);
  const ImageGeometry c32w = make_geometry(model_named("c32w").nominal, 2000, 1);
  EXPECT_EQ(c32w.laser_to_row[2], 16);
  EXPECT_EQ(c32w.laser_to_row[10], 18);
  EXPECT_EQ(c32w.laser_to_row[29], 15);
}

}  // namespace
}  // namespace drivable::drivers
