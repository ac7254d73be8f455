// The whole chain on synthetic scenes with ground truth: ground precision / recall of the point labels and the
// IoU of the drivable cells against the geometric truth, for several mounts, in the vehicle and the sensor frame.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace drivable::pipeline {
namespace {

using test::SceneParams;

struct Scores {
  double precision = 0.0, recall = 0.0, f1 = 0.0, iou = 0.0;
};

// Drivable IoU is scored within this distance of the vehicle and within the sensor's ground coverage.
constexpr float kEvalRadiusM = 30.0f;

Scores score(const SceneParams& p, const test::SceneFrame& s) {
  const auto& b = s.frame.perception;
  long tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < s.surface.size(); ++i) {
    if (b.point_label[i] == static_cast<uint8_t>(PointLabel::kNone)) continue;
    const bool truth = test::is_ground_surface(s.surface[i]);
    const bool pred = b.point_label[i] == static_cast<uint8_t>(PointLabel::kGround);
    tp += truth && pred;
    fp += !truth && pred;
    fn += truth && !pred;
  }
  long inter = 0, uni = 0;
  const GridShape& g = b.grid;
  const std::vector<float> reach = test::ground_coverage(s.surface, s.truth_x, s.truth_y);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const float x = g.centre_x(r), y = g.centre_y(c);
      if (x * x + y * y > kEvalRadiusM * kEvalRadiusM || !test::covered(reach, x, y)) continue;
      const bool truth = test::truly_drivable(p, x, y);
      const bool pred = s.frame.grid.cls[static_cast<std::size_t>(g.index(r, c))] == static_cast<uint8_t>(CellClass::kDrivable);
      inter += truth && pred;
      uni += truth || pred;
    }
  }
  Scores out;
  out.precision = tp + fp > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fp) : 0.0;
  out.recall = tp + fn > 0 ? static_cast<double>(tp) / static_cast<double>(tp + fn) : 0.0;
  out.f1 = out.precision + out.recall > 0 ? 2 * out.precision * out.recall / (out.precision + out.recall) : 0.0;
  out.iou = uni > 0 ? static_cast<double>(inter) / static_cast<double>(uni) : 0.0;
  return out;
}

Scores run_scene(const SceneParams& p, int scans, MountEstimate* mount = nullptr) {
  const auto elevations = test::hdl64_like_elevations();
  const config::Config config = test::make_test_config(p);
  StageList stages = make_perception_stages(config, test::make_test_geometry(elevations, p.cols));
  auto s = std::make_unique<test::SceneFrame>();
  test::make_scene_frame(config, p, elevations, *s);
  for (int k = 0; k < scans; ++k) run_stages(stages, s->frame);
  if (mount) *mount = s->frame.perception.mount;
  const Scores out = score(p, *s);
  std::printf("  h=%.2f roll=%.1f pitch=%.1f %s: ground P=%.4f R=%.4f F1=%.4f, drivable IoU=%.4f\n", p.height_m,
              p.roll_deg, p.pitch_deg, p.vehicle_frame ? "vehicle" : "sensor", out.precision, out.recall, out.f1,
              out.iou);
  return out;
}

// Thresholds: the measured scores of docs/perception.md minus a small margin, so a regression fails the test.
TEST(PerceptionEndToEnd, ConfiguredMountRoadWithBoxAndCurbs) {
  SceneParams p;
  const Scores s = run_scene(p, 3);
  EXPECT_GT(s.precision, 0.99);
  EXPECT_GT(s.recall, 0.99);
  EXPECT_GT(s.iou, 0.91);
}

TEST(PerceptionEndToEnd, EstimatedMountAcrossHeightsAndTilts) {
  struct Case {
    float h, roll, pitch;
    double min_iou;
  };
  for (const Case c : {Case{0.5f, 0.0f, 0.0f, 0.80}, Case{1.73f, 0.0f, 0.0f, 0.90}, Case{2.5f, 0.0f, 0.0f, 0.90},
                       Case{1.0f, 5.0f, -10.0f, 0.78}, Case{2.0f, -15.0f, 0.0f, 0.85},
                       Case{1.5f, 0.0f, 15.0f, 0.90}}) {
    SceneParams p;
    p.height_m = c.h;
    p.roll_deg = c.roll;
    p.pitch_deg = c.pitch;
    p.vehicle_frame = false;
    p.cols = 1024;  // half the HDL-64E column count (its 20 Hz mode) keeps the test short
    MountEstimate m;
    const Scores s = run_scene(p, 2, &m);
    SCOPED_TRACE(testing::Message() << "h=" << c.h << " roll=" << c.roll << " pitch=" << c.pitch);
    ASSERT_TRUE(m.valid);
    EXPECT_NEAR(m.height_m, c.h, 0.05);
    EXPECT_NEAR(m.roll_deg, c.roll, 0.5);
    EXPECT_NEAR(m.pitch_deg, c.pitch, 0.5);
    EXPECT_GT(s.f1, 0.99);
    EXPECT_GT(s.iou, c.min_iou);
  }
}

}  // namespace
}  // namespace drivable::pipeline
