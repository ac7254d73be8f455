// Ray casting against analytic truth: flat-ground rings at range h / sin(-elevation), walls at known distances,
// potholes, motion during the sweep, and the noise model's statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "test/tools/sim/sim_test_models.h"
#include "tools/simcore/scene_yaml.h"
#include "tools/simcore/sensor_sim.h"

namespace drivable::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Scene scene_from(const std::string& text) {
  SceneResult r = parse_scene(text, "test");
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].to_string());
  return r.scene;
}

SweepOptions quiet(double mount_z) {
  SweepOptions o;
  o.range_sigma_m = 0.0;
  o.mount.z = mount_z;
  return o;
}

TEST(RayCast, FlatGroundRingsAtAnalyticRange) {
  const Scene scene = scene_from("name: flat\ntrajectory: {speed_mps: 0}\n");
  const World world(scene);
  const auto model = test::vlp16_like();
  for (double h : {0.5, 1.8, 2.5}) {
    SensorSweep sweep(world, model, model.nominal, quiet(h));
    GroupSample g;
    int checked = 0;
    for (int64_t n = 0; n < 1800; n += 37) {
      sweep.simulate(n, g);
      for (int l = 0; l < 16; ++l) {
        const double e = model.nominal.laser[static_cast<std::size_t>(l)].elevation_deg * kDeg;
        const auto li = static_cast<std::size_t>(l);
        if (e >= 0) {
          EXPECT_EQ(g.range_m[li], 0.0f) << "upward beam hit something on an empty flat world";
          continue;
        }
        const double expect = h / std::sin(-e);
        if (expect > model.max_range_m) {
          EXPECT_EQ(g.range_m[li], 0.0f);
          continue;
        }
        EXPECT_NEAR(g.range_m[li], expect, 2e-3) << "laser " << l << " h " << h;
        EXPECT_EQ(g.label[li], static_cast<uint8_t>(PointLabel::kGroundOther));
        ++checked;
      }
    }
    EXPECT_GT(checked, 100);
  }
}

TEST(RayCast, WallAheadAndRoadLabel) {
  const Scene scene = scene_from(R"(name: wall
road: [[[-50, -5], [50, -5], [50, 5], [-50, 5]]]
obstacles: [{type: wall, from: [10, -20], to: [10, 20], height_m: 5, thickness_m: 0.2}]
trajectory: {speed_mps: 0}
)");
  const World world(scene);
  const auto model = test::vlp16_like();
  SensorSweep sweep(world, model, model.nominal, quiet(1.8));
  GroupSample g;
  sweep.simulate(0, g);  // azimuth 0 = straight ahead
  // Laser 1 (+1 deg) and laser 14 (-1 deg) hit the wall face at x = 9.9 m.
  for (int l : {1, 14}) {
    const double e = model.nominal.laser[static_cast<std::size_t>(l)].elevation_deg * kDeg;
    const double az = g.laser_azimuth_deg[static_cast<std::size_t>(l)] * kDeg;
    EXPECT_NEAR(g.range_m[static_cast<std::size_t>(l)], 9.9 / (std::cos(e) * std::cos(az)), 2e-3);
    EXPECT_EQ(g.label[static_cast<std::size_t>(l)], static_cast<uint8_t>(PointLabel::kObstacle));
  }
  // Laser 0 (-15 deg) lands on the road at 1.8 / tan(15 deg) = 6.72 m, before the wall.
  EXPECT_NEAR(g.range_m[0], 1.8 / std::sin(15 * kDeg), 2e-3);
  EXPECT_EQ(g.label[0], static_cast<uint8_t>(PointLabel::kGroundRoad));
}

TEST(RayCast, PotholeIsNegativeObstacleAndDeeper) {
  const Scene scene = scene_from(R"(name: hole
holes: [{kind: pothole, x: 6.72, y: 0, radius_m: 1.5, depth_m: 0.3}]
trajectory: {speed_mps: 0}
)");
  const World world(scene);
  const auto model = test::vlp16_like();
  SensorSweep sweep(world, model, model.nominal, quiet(1.8));
  GroupSample g;
  sweep.simulate(0, g);
  // The -15 deg beam would meet flat ground at 6.72 m; the hole bottom is 0.3 m lower, so the beam goes on to
  // (1.8 + 0.3) / sin(15 deg), still inside the 1.5 m radius.
  EXPECT_NEAR(g.range_m[0], 2.1 / std::sin(15 * kDeg), 5e-3);
  EXPECT_EQ(g.label[0], static_cast<uint8_t>(PointLabel::kNegativeObstacle));
  // Laser 2 (-13 deg) passes over the hole and meets its far wall at 6.72 + 1.5 m, also a negative obstacle.
  EXPECT_NEAR(g.range_m[2], 8.22 / std::cos(13 * kDeg), 0.01);
  EXPECT_EQ(g.label[2], static_cast<uint8_t>(PointLabel::kNegativeObstacle));
}

TEST(RayCast, VehicleMotionShowsDuringTheSweep) {
  const Scene scene = scene_from(R"(name: moving
obstacles: [{type: wall, from: [20, -50], to: [20, 50], height_m: 5, thickness_m: 0.2}]
trajectory: {speed_mps: 10}
)");
  const World world(scene);
  const auto model = test::vlp16_like();
  SensorSweep sweep(world, model, model.nominal, quiet(1.8));
  GroupSample first, next;
  sweep.simulate(0, first);
  sweep.simulate(sweep.first_group(1), next);  // one rotation (0.1 s at 600 rpm) later, azimuth ~0 again
  EXPECT_EQ(next.frame, 1);
  const double dt = static_cast<double>(next.time_ns - first.time_ns) * 1e-9;
  EXPECT_NEAR(dt, 0.1, 1e-3);
  const double e = 1.0 * kDeg;  // laser 1
  EXPECT_NEAR((first.range_m[1] - next.range_m[1]) * std::cos(e), 10.0 * dt, 0.02);
}

TEST(RayCast, SlopeFollowedByTheVehicle) {
  const Scene scene = scene_from("name: hill\nground: {grade_percent: 10}\ntrajectory: {x: 5, speed_mps: 0}\n");
  const World world(scene);
  const Pose6 p = vehicle_pose(world, 0.0);
  EXPECT_NEAR(p.z, 0.5, 1e-9);
  EXPECT_NEAR(p.pitch, -std::atan(0.10), 1e-9);  // nose up on an uphill grade
  EXPECT_NEAR(p.roll, 0.0, 1e-9);
  // On the slope, the vehicle-relative geometry is that of flat ground: the -15 deg beam ahead and behind
  // see the same range 1.8 / sin(15 deg).
  const auto model = test::vlp16_like();
  SensorSweep sweep(world, model, model.nominal, quiet(1.8));
  GroupSample ahead, behind;
  sweep.simulate(0, ahead);
  sweep.simulate(900, behind);  // azimuth 180
  EXPECT_NEAR(ahead.range_m[0], behind.range_m[0], 0.01);
  EXPECT_NEAR(ahead.range_m[0], 1.8 / std::sin(15 * kDeg), 0.05);
}

TEST(RayCast, NoiseDropoutAndSpuriousRates) {
  const Scene scene = scene_from("name: flat\n");
  const World world(scene);
  const auto model = test::vlp16_like();
  SweepOptions o = quiet(1.8);
  o.range_sigma_m = 0.05;
  o.dropout = 0.2;
  o.spurious_rate = 0.05;
  SensorSweep sweep(world, model, model.nominal, o);
  GroupSample g;
  int ground = 0, dropped = 0, noise = 0;
  double sum = 0, sum2 = 0;
  const double expect = 1.8 / std::sin(15 * kDeg);
  for (int64_t n = 0; n < 4000; ++n) {
    sweep.simulate(n, g);
    if (g.label[0] == static_cast<uint8_t>(PointLabel::kNoise)) {
      ++noise;
    } else if (g.range_m[0] == 0.0f) {
      ++dropped;
    } else {
      ++ground;
      const double e = g.range_m[0] - expect;
      sum += e;
      sum2 += e * e;
    }
  }
  EXPECT_NEAR(noise / 4000.0, 0.05, 0.015);
  EXPECT_NEAR(dropped / 4000.0, 0.95 * 0.2, 0.025);
  EXPECT_NEAR(sum / ground, 0.0, 0.005);
  EXPECT_NEAR(std::sqrt(sum2 / ground), 0.05, 0.005);
}

}  // namespace
}  // namespace drivable::sim
