// Accuracy regression: renders a fast subset of the scene library for the VLP-16, runs the evaluation exactly as
// drivable-eval does (the daemon's stages and default configuration) and fails when a score falls below what the
// method achieved when the threshold was set. Thresholds only go up (issue 5); the measured values and the date
// are in docs/evaluation.md. Set DRIVABLE_ACCURACY_PRINT=1 to print the scores.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "drivers/registry/registry.h"
#include "test/support/test_paths.h"
#include "tools/simcore/capture.h"
#include "tools/simcore/evaluate.h"
#include "tools/simcore/scene_yaml.h"
#include "test/support/temp_dir.h"

namespace drivable::sim {
namespace {

struct SceneThreshold {
  const char* scene;
  double ground_f1;     // minimum, fraction
  double drivable_iou;  // minimum
  double obstacle_iou;  // minimum
};

// Measured 2026-12-13 (session 3: deskew and E8-E13) with 2 frames, VLP-16, default configuration, the mount
// configured (the scene's); thresholds about 0.5 points below.
constexpr SceneThreshold kThresholds[] = {
    {"urban-curbs", 0.957, 0.762, 0.690},   // measured 0.9621 / 0.7679 / 0.6958
    {"road-blocked", 0.989, 0.821, 0.000},  // measured 0.9948 / 0.8265 / 0.0000 (barrier never seen as obstacle)
    {"open-area", 0.993, 0.975, 0.422},     // measured 0.9985 / 0.9803 / 0.4272
};

class SceneAccuracy : public ::testing::TestWithParam<SceneThreshold> {};

TEST_P(SceneAccuracy, ScoresStayAtOrAboveThresholds) {
  const SceneThreshold& t = GetParam();
  const auto scene_path = drivable::test::source_dir() / "test" / "scenes" / (std::string(t.scene) + ".yaml");
  const SceneResult parsed = load_scene_file(scene_path.string());
  ASSERT_TRUE(parsed.ok()) << parsed.errors[0].to_string();
  const drivers::SensorModel* model = drivers::find_model("vlp16");
  ASSERT_NE(model, nullptr);
  const drivable::test::TempDir temp(std::string("drivable-accuracy-") + t.scene);  // unique: runs may overlap
  const auto& dir = temp.path();
  const World world(parsed.scene);
  CaptureOptions o;
  o.frames = 2;
  o.out_dir = dir.string();
  o.scene_file = scene_path.string();
  o.sweep.mount = mount_pose(parsed.scene.sensor);
  o.sweep.seed = parsed.scene.sensor.seed;
  o.sweep.range_sigma_m = parsed.scene.sensor.range_sigma_m;
  auto encoder = drivers::make_encoder(*model, model->nominal, false);
  write_capture(world, *model, model->nominal, *encoder, o);

  EvalOptions eo;
  eo.sim_dir = dir.string();
  const EvalReport r = eval_sim(eo);
  if (std::getenv("DRIVABLE_ACCURACY_PRINT") != nullptr) std::fprintf(stderr, "%s\n%s", t.scene, to_text(r).c_str());
  EXPECT_EQ(r.frames, 2);
  ASSERT_TRUE(r.ground_scored);
  ASSERT_TRUE(r.grid_scored);
  EXPECT_GE(*r.ground.f1(), t.ground_f1) << t.scene;
  EXPECT_GE(r.grid.drivable.iou().value_or(0.0), t.drivable_iou) << t.scene;
  EXPECT_GE(r.grid.obstacle.iou().value_or(0.0), t.obstacle_iou) << t.scene;
  EXPECT_LT(static_cast<double>(r.points_unmatched), 0.01 * static_cast<double>(r.points_matched)) << t.scene;
}

INSTANTIATE_TEST_SUITE_P(Library, SceneAccuracy, ::testing::ValuesIn(kThresholds), [](const auto& param_info) {
  std::string s = param_info.param.scene;
  for (char& c : s) c = (c == '-') ? '_' : c;
  return s;
});

}  // namespace
}  // namespace drivable::sim
