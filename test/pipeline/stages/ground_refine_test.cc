// Ground label refinements (ground_refine.h) on hand-built grids and columns.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "pipeline/stages/ground_refine.h"

namespace drivable::pipeline {
namespace {

constexpr auto kGround = static_cast<uint8_t>(PointLabel::kGround);
constexpr auto kObstacle = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr auto kNone = static_cast<uint8_t>(PointLabel::kNone);

struct Points {
  std::vector<float> x, y, z, r;
  void add(float px, float py, float pz, bool valid = true) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
    r.push_back(valid ? 1.0f : 0.0f);
  }
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

TEST(GroundRefine, APointFarAboveTheLowestModelAroundItIsAnObstacle) {
  // 5 x 5 grid, G = 0 m everywhere except cell (2, 2), whose model sits at 0.7 m (a wall foot seen by one beam: one
  // point, flat, so Max-Min and Eq. 4 called it ground). Points: one in (2, 2) at 0.7 m, one in (2, 2) at 0.2 m
  // (within 0.25 m of the floor: stays ground), one in (0, 0) at 0 m.
  const GroundModelParams model;
  const GroundRefineParams params;
  std::vector<float> g(25, g_from_height(0.0f, model.height_limit_m));
  g[12] = g_from_height(0.7f, model.height_limit_m);
  Points p;
  p.add(0.0f, 0.0f, 0.7f);
  p.add(0.0f, 0.0f, 0.2f);
  p.add(0.0f, 0.0f, 0.0f);
  const std::vector<int32_t> cell{12, 12, 0};
  std::vector<uint8_t> label{kGround, kGround, kGround};
  std::vector<uint16_t> ground_count(25, 0), obstacle_count(25, 0);
  ground_count[12] = 2;
  ground_count[0] = 1;
  std::vector<float> floor(25);
  std::vector<uint32_t> stamp(25);
  EXPECT_EQ(reject_raised_ground(p.view(), cell, g, 5, 5, model, params, label, ground_count, obstacle_count, floor,
                                 stamp, 1),
            1);
  EXPECT_EQ(label, (std::vector<uint8_t>{kObstacle, kGround, kGround}));
  EXPECT_EQ(ground_count[12], 1);
  EXPECT_EQ(obstacle_count[12], 1);
  // The same cell among cells at 0.6 m (a raised plateau, e.g. a loading dock floor): its floor is 0.6 m, so the
  // point at 0.7 m stays ground. The new scan number makes the cached floors stale.
  std::fill(g.begin(), g.end(), g_from_height(0.6f, model.height_limit_m));
  g[12] = g_from_height(0.7f, model.height_limit_m);
  label = {kGround, kGround, kGround};
  EXPECT_EQ(reject_raised_ground(p.view(), cell, g, 5, 5, model, params, label, ground_count, obstacle_count, floor,
                                 stamp, 2),
            0);
  EXPECT_EQ(label[0], kGround);
}

TEST(GroundRefine, InAnObstacleCellOnlyTheLowestPointsAreGround) {
  // Cell 0 is a Max-Min obstacle cell 2 m tall (a wall foot) with its lowest point at 0.00 m; its points at 0.03 m (within
  // vh_th = 0.05 m) stay ground, the one at 0.12 m (within Z_th of the model, so Eq. 4 said ground) does not. Cell 1
  // is a ground cell: its point at 0.12 m is untouched.
  Points p;
  p.add(0.0f, 0.0f, 0.0f);
  p.add(0.0f, 0.0f, 0.03f);
  p.add(0.0f, 0.0f, 0.12f);
  p.add(0.0f, 0.0f, 0.12f);
  const std::vector<int32_t> cell{0, 0, 0, 1};
  const std::vector<uint8_t> state{static_cast<uint8_t>(CellState::kObstacle), static_cast<uint8_t>(CellState::kGround)};
  const std::vector<float> min_z{0.0f, 0.0f}, max_z{2.0f, 0.12f};
  std::vector<uint8_t> label{kGround, kGround, kGround, kGround};
  std::vector<uint16_t> ground_count{3, 1}, obstacle_count{0, 0};
  EXPECT_EQ(split_obstacle_cells(p.view(), cell, state, min_z, max_z, GroundModelParams{}, GroundRefineParams{},
                                 label, ground_count, obstacle_count),
            1);
  EXPECT_EQ(label, (std::vector<uint8_t>{kGround, kGround, kObstacle, kGround}));
  EXPECT_EQ(ground_count, (std::vector<uint16_t>{2, 1}));
  EXPECT_EQ(obstacle_count, (std::vector<uint16_t>{1, 0}));
  // A kerb cell (spread 0.2 m, below tall_spread_m) is not split: its sidewalk points stay ground.
  const std::vector<float> kerb_max{0.2f, 0.12f};
  label = {kGround, kGround, kGround, kGround};
  EXPECT_EQ(split_obstacle_cells(p.view(), cell, state, min_z, kerb_max, GroundModelParams{}, GroundRefineParams{},
                                 label, ground_count, obstacle_count),
            0);
}

TEST(GroundRefine, PointsBeyondTheMapContinueTheGroundOfTheirColumn) {
  // Two columns of 5 beams; rows 0-2 inside the map on flat ground rising 2 % (z = 0.02 d), rows 3-4 outside.
  // Column 0: the far points continue the grade (ground); column 1: row 3 is 1 m up (a wall: obstacle) and row 4 has
  // no return (stays kNone).
  Points p;
  const float d[5] = {10.0f, 20.0f, 30.0f, 60.0f, 90.0f};
  const auto index = [](int r, int c) { return static_cast<std::size_t>(r * 2 + c); };
  std::vector<int32_t> cell(10, -1);
  std::vector<uint8_t> label(10, kNone);
  for (int r = 0; r < 5; ++r) {
    for (int c = 0; c < 2; ++c) {
      float z = 0.02f * d[r];
      if (c == 1 && r == 3) z += 1.0f;
      p.add(d[r], 0.0f, z, !(c == 1 && r == 4));
      if (r < 3) {
        cell[index(r, c)] = 7;
        label[index(r, c)] = kGround;
      }
    }
  }
  std::vector<ColumnGround> columns(2);
  EXPECT_EQ(label_beyond_map(p.view(), cell, 5, 2, GroundModelParams{}, GroundRefineParams{}, label, columns), 2);
  EXPECT_EQ(label[index(3, 0)], kGround);
  EXPECT_EQ(label[index(4, 0)], kGround);
  EXPECT_EQ(label[index(3, 1)], kObstacle);
  EXPECT_EQ(label[index(4, 1)], kNone);
  // Inside-map labels are not touched.
  EXPECT_EQ(label[index(0, 1)], kGround);
}

TEST(GroundRefine, APointBeyondTheMapWithoutGroundBelowIsAnObstacle) {
  Points p;
  p.add(10.0f, 0.0f, 0.0f);
  p.add(80.0f, 0.0f, 0.0f);
  std::vector<int32_t> cell{3, -1};
  std::vector<uint8_t> label{kObstacle, kNone};
  std::vector<ColumnGround> columns(1);
  EXPECT_EQ(label_beyond_map(p.view(), cell, 2, 1, GroundModelParams{}, GroundRefineParams{}, label, columns), 0);
  EXPECT_EQ(label[1], kObstacle);
}

}  // namespace
}  // namespace drivable::pipeline
