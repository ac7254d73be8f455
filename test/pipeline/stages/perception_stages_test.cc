// The stage list: order and names, the fusion method switch, and the previous area carried by the ego motion.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace drivable::pipeline {
namespace {

long count(const std::vector<uint8_t>& v) {
  long n = 0;
  for (uint8_t x : v) n += x != 0;
  return n;
}

struct Fixture {
  test::SceneParams p;
  std::vector<float> elevations = test::hdl64_like_elevations();
  config::Config config;
  std::unique_ptr<test::SceneFrame> scene = std::make_unique<test::SceneFrame>();
  explicit Fixture(int cols = 512) {
    p.cols = cols;
    config = test::make_test_config(p);
    test::make_scene_frame(config, p, elevations, *scene);
  }
};

TEST(PerceptionStages, ChainOrderAndNames) {
  Fixture f;
  const StageList stages = make_perception_stages(f.config, test::make_test_geometry(f.elevations, f.p.cols));
  std::vector<std::string> names;
  for (const auto& s : stages) names.emplace_back(s->name());
  EXPECT_EQ(names, (std::vector<std::string>{"deskew", "mount", "elevation", "ground", "road", "reachable", "fusion", "grid"}));
}

TEST(PerceptionStages, VotingIsSelectableAndStricterWithThree) {
  Fixture f;
  long drivable[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    config::Config c = f.config;
    c.perception.fusion = k == 0 ? config::FusionMethod::kVote2 : config::FusionMethod::kVote3;
    StageList stages = make_perception_stages(c, test::make_test_geometry(f.elevations, f.p.cols));
    run_stages(stages, f.scene->frame);
    // First scan: M1 is empty, so three votes are impossible and v_th = 3 gives nothing.
    drivable[k] = count(f.scene->frame.perception.drivable);
  }
  EXPECT_GT(drivable[0], 1000);
  EXPECT_EQ(drivable[1], 0);
}

TEST(PerceptionStages, PreviousAreaFollowsTheEgoMotion) {
  Fixture f;
  StageList stages = make_perception_stages(f.config, test::make_test_geometry(f.elevations, f.p.cols));
  f.scene->frame.pose.valid = true;
  run_stages(stages, f.scene->frame);
  const std::vector<uint8_t> first = f.scene->frame.perception.drivable;
  // The vehicle moves 2 m forward: M1 of the next scan is the first result shifted back by 10 cells.
  f.scene->frame.pose.x = 2.0;
  run_stages(stages, f.scene->frame);
  const auto& g = f.scene->frame.perception.grid;
  const auto& m1 = f.scene->frame.perception.previous_moved;
  long compared = 0, equal = 0;
  for (int r = 0; r + 10 < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      ++compared;
      equal += m1[static_cast<std::size_t>(g.index(r, c))] == first[static_cast<std::size_t>(g.index(r + 10, c))];
    }
  }
  EXPECT_EQ(equal, compared);
  EXPECT_GT(count(m1), 1000);
}

TEST(PerceptionStages, OutputGridClassesAgreeWithTheBuffers) {
  Fixture f;
  StageList stages = make_perception_stages(f.config, test::make_test_geometry(f.elevations, f.p.cols));
  run_stages(stages, f.scene->frame);
  const auto& b = f.scene->frame.perception;
  const auto& grid = f.scene->frame.grid;
  long obstacles = 0;
  for (std::size_t c = 0; c < grid.cells(); ++c) {
    if (b.obstacle_cell[c]) {
      EXPECT_EQ(grid.cls[c], static_cast<uint8_t>(CellClass::kObstacle));
      ++obstacles;
    } else if (b.drivable[c] && !b.step_cell[c]) {
      EXPECT_EQ(grid.cls[c], static_cast<uint8_t>(CellClass::kDrivable));
    }
  }
  EXPECT_GT(obstacles, 5);  // the box front
  // Height layer: the road around the vehicle is at z = 0.
  const auto centre = static_cast<std::size_t>(b.grid.index(b.grid.vehicle_row + 30, b.grid.vehicle_col));
  EXPECT_NEAR(grid.height_m[centre], 0.0f, 0.03f);
}

}  // namespace
}  // namespace drivable::pipeline
