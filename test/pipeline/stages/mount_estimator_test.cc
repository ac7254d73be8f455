// Mount estimation from the ground: plane fit on synthetic points, the level transform, the configured-pose check,
// and the mount stage on rendered scans (the estimate exposed in the frame; a knocked sensor flagged).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "pipeline/stages/mount_estimator.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace drivable::pipeline {
namespace {

struct Cloud {
  std::vector<float> x, y, z, r;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

// Ground z = -h + a x + b y sampled on a polar pattern, plus a wall of points 1 m above it at x = 8.
Cloud tilted_ground(float h, float a, float b) {
  Cloud c;
  for (int ring = 0; ring < 20; ++ring) {
    for (int k = 0; k < 90; ++k) {
      const float d = 2.0f + static_cast<float>(ring);
      const float t = 2.0f * std::numbers::pi_v<float> * static_cast<float>(k) / 90.0f;
      const float x = d * std::cos(t), y = d * std::sin(t);
      c.x.push_back(x);
      c.y.push_back(y);
      c.z.push_back(-h + a * x + b * y);
      c.r.push_back(1.0f);
    }
  }
  for (int k = 0; k < 50; ++k) {
    c.x.push_back(8.0f);
    c.y.push_back(-2.5f + 0.1f * static_cast<float>(k));
    c.z.push_back(-h + 1.0f + a * 8.0f);
    c.r.push_back(1.0f);
  }
  return c;
}

TEST(MountEstimator, PlaneFitFindsHeightAndTilt) {
  std::array<int32_t, kPlaneBins> bins{};
  const Cloud c = tilted_ground(1.2f, 0.1f, -0.05f);
  const PlaneFit fit = fit_ground_plane(c.view(), PlaneFitParams{}, bins);
  ASSERT_TRUE(fit.valid);
  // n ~ (-0.1, 0.05, 1) / |.|; distance from the origin to the plane = 1.2 / |(-0.1, 0.05, 1)| = 1.19257.
  const float norm = std::sqrt(0.01f + 0.0025f + 1.0f);
  EXPECT_NEAR(fit.nx, -0.1f / norm, 1e-3f);
  EXPECT_NEAR(fit.ny, 0.05f / norm, 1e-3f);
  EXPECT_NEAR(fit.d, 1.2f / norm, 1e-3f);
  EXPECT_LT(fit.rms_m, 0.01f);
}

TEST(MountEstimator, LevellingPutsTheGroundAtZeroForEveryMount) {
  for (const auto& [h, roll, pitch] : {std::tuple{0.5f, 0.0f, 0.0f}, std::tuple{2.5f, 15.0f, 0.0f},
                                       std::tuple{1.0f, -5.0f, 12.0f}}) {
    // Render the ground points of a scene in the sensor frame, estimate, level: the road must be at z = 0.
    test::SceneParams p;
    p.height_m = h;
    p.roll_deg = roll;
    p.pitch_deg = pitch;
    p.with_box = false;
    p.vehicle_frame = false;
    p.cols = 512;
    const auto elevations = test::hdl64_like_elevations();
    const config::Config config = test::make_test_config(p);
    auto s = std::make_unique<test::SceneFrame>();
    test::make_scene_frame(config, p, elevations, *s);
    MountStage stage(config, test::make_test_geometry(elevations, p.cols));
    stage.process(s->frame);
    const MountEstimate& m = s->frame.perception.mount;
    SCOPED_TRACE(testing::Message() << "h=" << h << " roll=" << roll << " pitch=" << pitch);
    ASSERT_TRUE(m.valid);
    EXPECT_NEAR(m.height_m, h, 0.03);
    EXPECT_NEAR(m.roll_deg, roll, 0.5);
    EXPECT_NEAR(m.pitch_deg, pitch, 0.5);
    ASSERT_TRUE(s->frame.perception.use_levelled);
    double worst = 0.0;
    for (std::size_t i = 0; i < s->surface.size(); ++i) {
      if (s->surface[i] != static_cast<uint8_t>(test::Surface::kRoad)) continue;
      if (std::hypot(s->frame.perception.level_x[i], s->frame.perception.level_y[i]) > 20.0f) continue;
      worst = std::max(worst, std::fabs(static_cast<double>(s->frame.perception.level_z[i])));
    }
    EXPECT_LT(worst, 0.1);
  }
}

TEST(MountEstimator, ConfiguredPoseThatDisagreesWithTheGroundIsFlagged) {
  // The scene is rendered in the vehicle frame with the sensor at 1.73 m, but the configuration claims 1.43 m:
  // the assembler then puts the ground at z = 1.43 - 1.73 = -0.3, beyond the 0.2 m tolerance.
  test::SceneParams p;
  p.cols = 512;
  p.with_box = false;
  const auto elevations = test::hdl64_like_elevations();
  config::Config config = test::make_test_config(p);
  auto s = std::make_unique<test::SceneFrame>();
  test::make_scene_frame(config, p, elevations, *s);
  for (auto& z : s->frame.scan.image.z) z -= 0.3f;
  config.sensors[0].mount->z_m = 1.43;
  MountStage stage(config, test::make_test_geometry(elevations, p.cols));
  const MountCheckParams defaults;
  for (int k = 0; k < defaults.scans_to_flag - 1; ++k) stage.process(s->frame);
  EXPECT_FALSE(s->frame.perception.mount.disagrees);  // not yet: needs scans_to_flag scans in a row
  stage.process(s->frame);
  EXPECT_TRUE(s->frame.perception.mount.disagrees);
  EXPECT_EQ(s->frame.perception.mount.disagreeing_scans, static_cast<uint64_t>(defaults.scans_to_flag));
  EXPECT_NEAR(s->frame.perception.mount.height_m, 1.73, 0.03);  // what the ground says

  // The same scan with the right pose: no disagreement.
  auto good = std::make_unique<test::SceneFrame>();
  const config::Config right = test::make_test_config(p);
  test::make_scene_frame(right, p, elevations, *good);
  MountStage fine(right, test::make_test_geometry(elevations, p.cols));
  for (int k = 0; k < defaults.scans_to_flag + 2; ++k) fine.process(good->frame);
  EXPECT_FALSE(good->frame.perception.mount.disagrees);
  EXPECT_EQ(good->frame.perception.mount.disagreeing_scans, 0u);
}

TEST(MountEstimator, PlaneCheckTolerances) {
  PlaneFit level{true, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 100};
  EXPECT_FALSE(plane_disagrees(level, MountCheckParams{}));
  PlaneFit raised = level;
  raised.d = -0.25f;  // ground at z = 0.25
  EXPECT_TRUE(plane_disagrees(raised, MountCheckParams{}));
  PlaneFit tilted = level;
  const float t = 5.0f * std::numbers::pi_v<float> / 180.0f;
  tilted.nx = std::sin(t);
  tilted.nz = std::cos(t);
  EXPECT_TRUE(plane_disagrees(tilted, MountCheckParams{}));
}

TEST(MountEstimator, TheTiltVoteFindsTheLowestWellSupportedPlane) {
  // Sensor 1.7 m over a road pitched 8 degrees (ground z = -1.7 + tan(8 deg) x in the sensor frame), the road where
  // |y| < 3 m; beside it raised sidewalks 0.15 m up (3.5-6 m, more candidates than the road: the plane with the most
  // support is the sidewalks', the road has ~60 % of it); and a small pit 0.5 m deep
  // (a few candidates, well under kLowerPlaneShare of the road's weight). The vote gives the road's tilt and height.
  const float a = std::tan(8.0f * std::numbers::pi_v<float> / 180.0f);
  Cloud c;
  std::vector<int32_t> idx;
  const auto add = [&](float x, float y, float up) {
    idx.push_back(static_cast<int32_t>(c.x.size()));
    c.x.push_back(x), c.y.push_back(y), c.z.push_back(-1.7f + a * x + up), c.r.push_back(1.0f);
  };
  for (float x = -20.0f; x <= 20.0f; x += 1.0f) {
    for (float y = -2.5f; y <= 2.5f; y += 1.0f) add(x, y, 0.0f);
    for (float y = 3.5f; y <= 6.0f; y += 0.5f) add(x, y, 0.15f), add(x, -y, 0.15f);
  }
  for (float x = 4.0f; x <= 5.0f; x += 0.5f) add(x, 0.2f, -0.5f);
  const PlaneFit v = vote_ground_plane(c.view(), idx, 16.0f);
  ASSERT_TRUE(v.valid);
  // The vote is a start: its 3-bin window (12 cm) can take a degree of roll that lays the road and one sidewalk
  // into it; the road's height it gets to within the window.
  const MountEstimate m = mount_from_plane(v);
  EXPECT_NEAR(m.pitch_deg, 8.0, 1.5);
  EXPECT_NEAR(m.roll_deg, 0.0, 1.5);
  // The road plane's height over it is 1.7 cos(8 deg) = 1.683 m; the sidewalks' 1.535 m.
  EXPECT_NEAR(v.d, 1.7f * std::cos(8.0f * std::numbers::pi_v<float> / 180.0f), 0.06f);
  // The full fit with the search refines it onto the road.
  std::array<int32_t, kPlaneBins> bins{};
  PlaneFitParams p;
  p.search_tilt_deg = 16.0f;
  const PlaneFit fit = fit_ground_plane(c.view(), p, bins);
  ASSERT_TRUE(fit.valid);
  EXPECT_NEAR(fit.d, 1.7f * std::cos(8.0f * std::numbers::pi_v<float> / 180.0f), 0.01f);
  const MountEstimate refined = mount_from_plane(fit);
  EXPECT_NEAR(refined.pitch_deg, 8.0, 0.2);
  EXPECT_NEAR(refined.roll_deg, 0.0, 0.2);
}

}  // namespace
}  // namespace drivable::pipeline
