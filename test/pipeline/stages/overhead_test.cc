// Overhead structure (overhead.h): points far above the ground make no obstacle.
#include <gtest/gtest.h>

#include <algorithm>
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

TEST(Overhead, CellsHighAboveTheLowestCellAroundThemLeaveTheMap) {
  // 40 x 40 cells of 0.2 m, blocks of 8 rows. Road cells at 0 m in rows 0-9 (blocks 0-1); a gantry underside at
  // 3.2 m in rows 14-17 (rows 16-17 are in block 2, which has no road: dropped through the 3 x 3 block floor); a car
  // roof at 1.5 m in row 12 (below the clearance: kept) and a bridge deck at 3.2 m in rows 36-39, more than 4.8 m from
  // any lower cell (kept: nothing to compare with).
  const GridShape g{40, 40, 0.2f, 0, 20};
  constexpr float kInf = std::numeric_limits<float>::infinity();
  std::vector<float> min_z(g.cells(), kInf), max_z(g.cells(), -kInf);
  std::vector<uint16_t> count(g.cells(), 0);
  std::vector<int32_t> pixel_cell;
  Points p;
  const auto put = [&](int r, int c, float z) {
    const auto i = static_cast<std::size_t>(g.index(r, c));
    min_z[i] = std::min(min_z[i], z), max_z[i] = std::max(max_z[i], z), ++count[i];
    pixel_cell.push_back(static_cast<int32_t>(i));
    p.add(z);
  };
  for (int r = 0; r < 10; ++r) put(r, 20, 0.0f);
  put(12, 20, 1.5f);
  for (int r = 14; r < 18; ++r) put(r, 20, 3.2f);  // 14-15 in block 1 (with the road), 16-17 in block 2
  for (int r = 36; r < 40; ++r) put(r, 20, 3.2f);
  std::vector<float> scratch(2 * overhead_blocks(g));
  EXPECT_EQ(drop_overhead_cells(g, 2.5f, p.view(), pixel_cell, CellStats{min_z, max_z, count}, scratch), 4);
  const auto cell = [&](int r) { return static_cast<std::size_t>(g.index(r, 20)); };
  for (int r : {14, 15, 16, 17}) {
    EXPECT_EQ(count[cell(r)], 0) << r;
    EXPECT_EQ(min_z[cell(r)], kInf) << r;
  }
  EXPECT_EQ(count[cell(12)], 1);
  EXPECT_EQ(count[cell(36)], 1);
  EXPECT_EQ(count[cell(0)], 1);
  // The points of dropped cells leave the map; the others keep their cell.
  EXPECT_EQ(std::count(pixel_cell.begin(), pixel_cell.end(), -1), 4);
  EXPECT_EQ(pixel_cell[10], static_cast<int32_t>(cell(12)));
}

}  // namespace
}  // namespace drivable::pipeline
