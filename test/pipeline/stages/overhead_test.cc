// Overhead structure (overhead.h): points far above the ground make no obstacle.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <vector>

#include "pipeline/stages/overhead.h"

namespace drivable::pipeline {
namespace {

struct Points {
  std::vector<float> x, y, z, r;
  void add(float pz) {
    x.push_back(0.0f);
    y.push_back(0.0f);
    z.push_back(pz);
    r.push_back(1.0f);
  }
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

TEST(Overhead, TheMaxMinSpreadLeavesOutPointsAboveTheClearance) {
  // Cell 0: road at 0.00 and 0.02 m and a gantry at 3.2 m: spread 0.02 m once the gantry is left out.
  // Cell 1: road at 0.0 and a car roof at 1.5 m: the car stays (spread 1.5 m).
  Points p;
  for (float z : {0.0f, 0.02f, 3.2f, 0.0f, 1.5f}) p.add(z);
  const std::vector<int32_t> cell{0, 0, 0, 1, 1};
  std::vector<float> min_z{0.0f, 0.0f}, max_z{3.2f, 1.5f};
  std::vector<uint16_t> count{3, 2};
  EXPECT_EQ(clip_overhead_spread(p.view(), cell, 2.5f, CellStats{min_z, max_z, count}), 1);
  EXPECT_FLOAT_EQ(max_z[0], 0.02f);
  EXPECT_FLOAT_EQ(max_z[1], 1.5f);
}

TEST(Overhead, ObstaclePointsHighAboveTheGroundModelDoNotCountForTheCell) {
  // Both cells have the ground model at 0 m. Cell 0 saw only a branch at 2.8 m (two obstacle points): they no longer
  // count; cell 1's obstacle point at 1.0 m (a person) still does.
  const GroundModelParams model;
  Points p;
  for (float z : {2.8f, 2.9f, 1.0f}) p.add(z);
  const std::vector<int32_t> cell{0, 0, 1};
  const std::vector<float> g(2, g_from_height(0.0f, model.height_limit_m));
  const auto obstacle = static_cast<uint8_t>(PointLabel::kObstacle);
  const std::vector<uint8_t> label{obstacle, obstacle, obstacle};
  std::vector<uint16_t> obstacles{2, 1};
  EXPECT_EQ(discount_overhead_obstacles(p.view(), cell, g, model, 2.5f, label, obstacles), 2);
  EXPECT_EQ(obstacles, (std::vector<uint16_t>{0, 1}));
}

}  // namespace
}  // namespace drivable::pipeline
