// Elevation map (Eq. 2, Max-Min) and ground model (Eqs. 4-7) on small hand-built inputs; expected values were
// worked out by hand from the equations.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {
namespace {

struct Cloud {
  std::vector<float> x, y, z, r;
  void add(float px, float py, float pz) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
    r.push_back(1.0f);
  }
  void add_missing() {
    x.push_back(0.0f);
    y.push_back(0.0f);
    z.push_back(0.0f);
    r.push_back(0.0f);
  }
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

// 4 x 4 cells of 0.2 m, vehicle at cell (1, 1): x in [-0.2, 0.6), y in [-0.2, 0.6).
const GridShape kTiny{4, 4, 0.2f, 1, 1};

TEST(ElevationMap, ProjectsPointsIntoCellsOfEquation2) {
  Cloud c;
  c.add(0.05f, 0.05f, 0.0f);    // cell (1, 1)
  c.add(-0.05f, 0.45f, 0.0f);   // cell (0, 3)
  c.add(0.65f, 0.0f, 0.0f);     // beyond x: outside
  c.add_missing();
  std::vector<int32_t> pixel_cell(4, 99);
  std::vector<float> mn(kTiny.cells()), mx(kTiny.cells());
  std::vector<uint16_t> n(kTiny.cells());
  const int inside = project_points(c.view(), kTiny, pixel_cell, CellStats{mn, mx, n});
  EXPECT_EQ(inside, 2);
  EXPECT_EQ(pixel_cell[0], kTiny.index(1, 1));
  EXPECT_EQ(pixel_cell[1], kTiny.index(0, 3));
  EXPECT_EQ(pixel_cell[2], -1);
  EXPECT_EQ(pixel_cell[3], -1);
  EXPECT_EQ(n[static_cast<std::size_t>(kTiny.index(1, 1))], 1);
}

TEST(ElevationMap, MaxMinClassesCells) {
  Cloud c;
  c.add(0.05f, 0.05f, 0.00f);  // cell (1,1): spread 0.10 -> ground
  c.add(0.06f, 0.05f, 0.10f);
  c.add(0.25f, 0.05f, 0.00f);  // cell (2,1): spread 0.30 -> obstacle
  c.add(0.26f, 0.05f, 0.30f);
  std::vector<int32_t> pixel_cell(4);
  std::vector<float> mn(kTiny.cells()), mx(kTiny.cells());
  std::vector<uint16_t> n(kTiny.cells());
  std::vector<uint8_t> state(kTiny.cells());
  const CellStats stats{mn, mx, n};
  project_points(c.view(), kTiny, pixel_cell, stats);
  classify_cells(stats, 0.15f, state);
  EXPECT_EQ(state[static_cast<std::size_t>(kTiny.index(1, 1))], static_cast<uint8_t>(CellState::kGround));
  EXPECT_EQ(state[static_cast<std::size_t>(kTiny.index(2, 1))], static_cast<uint8_t>(CellState::kObstacle));
  EXPECT_EQ(state[static_cast<std::size_t>(kTiny.index(3, 3))], static_cast<uint8_t>(CellState::kUnknown));
}

// G per cell of kTiny from the points of `c`: project, classify (0.15 m), then the reference of Eq. 5 with the
// default parameters.
std::vector<float> reference_of(const Cloud& c) {
  std::vector<int32_t> pixel_cell(c.view().size());
  std::vector<float> mn(kTiny.cells()), mx(kTiny.cells()), g(kTiny.cells());
  std::vector<uint16_t> n(kTiny.cells()), low(kTiny.cells());
  std::vector<uint8_t> state(kTiny.cells());
  const CellStats stats{mn, mx, n};
  project_points(c.view(), kTiny, pixel_cell, stats);
  classify_cells(stats, 0.15f, state);
  init_reference(c.view(), pixel_cell, state, mn, GroundModelParams{}, low, g);
  return g;
}

TEST(GroundModel, ReferenceOfEquation5UsesTheLowPointsOnly) {
  Cloud c;
  // One ground cell with z = 0.00, 0.03, 0.10: L = {0.00, 0.03} (within vh_th = 0.05 of the minimum), mean 0.015,
  // G = 255 / 5 * (0.015 + 2.5) = 128.265.
  c.add(0.05f, 0.05f, 0.00f);
  c.add(0.06f, 0.05f, 0.03f);
  c.add(0.07f, 0.05f, 0.10f);
  const std::vector<float> g = reference_of(c);
  EXPECT_NEAR(g[static_cast<std::size_t>(kTiny.index(1, 1))], 128.265f, 1e-3f);
  EXPECT_EQ(g[static_cast<std::size_t>(kTiny.index(0, 0))], 0.0f);
  EXPECT_NEAR(height_from_g(g[static_cast<std::size_t>(kTiny.index(1, 1))], 5.0f), 0.015f, 1e-5f);
}

TEST(GroundModel, ReferenceKeepsGroundAboveHalfTheHeightLimitAndDropsGroundBelowIt) {
  // Ground 3.0 m above the vehicle (a hill 30 m ahead on a 15 % grade): G = 255 / 5 * (3.0 + 2.5) = 280.5, past
  // the 8-bit grey range of the paper's image but kept (G is float). Ground at -2.6 m: G < 0, unknown.
  Cloud c;
  c.add(0.05f, 0.05f, 3.0f);
  c.add(0.25f, 0.05f, -2.6f);
  const std::vector<float> g = reference_of(c);
  EXPECT_NEAR(g[static_cast<std::size_t>(kTiny.index(1, 1))], 280.5f, 1e-3f);
  EXPECT_EQ(g[static_cast<std::size_t>(kTiny.index(2, 1))], 0.0f);
}

TEST(GroundModel, GroundAboveHalfTheHeightLimitStaysOnlyWithinADrivableGrade) {
  // 1 x 200 cells of 0.2 m, vehicle at cell 0: ground 3.0 m up at 25 m (12 %) stays, 3.0 m up at 15 m (20 %: the
  // top of a wall one ring hit) does not; ground at 2.0 m (G <= 255) stays at any distance.
  const GridShape grid{200, 1, 0.2f, 0, 0};
  std::vector<float> g(grid.cells(), 0.0f);
  const auto cell = [&](float x) { return grid.cell_of(x, 0.05f); };
  const std::vector<int32_t> cells{cell(25.0f), cell(15.0f), cell(5.0f)};
  g[static_cast<std::size_t>(cells[0])] = g_from_height(3.0f, 5.0f);
  g[static_cast<std::size_t>(cells[1])] = g_from_height(3.0f, 5.0f);
  g[static_cast<std::size_t>(cells[2])] = g_from_height(2.0f, 5.0f);
  drop_steep_high_ground(grid, 5.0f, kHighGroundGrade, cells, g);
  EXPECT_NEAR(height_from_g(g[static_cast<std::size_t>(cells[0])], 5.0f), 3.0f, 1e-4f);
  EXPECT_EQ(g[static_cast<std::size_t>(cells[1])], 0.0f);
  EXPECT_NEAR(height_from_g(g[static_cast<std::size_t>(cells[2])], 5.0f), 2.0f, 1e-4f);
}

TEST(GroundModel, DilationOfEquation6FillsOnlyUnknownCellsWithTheMinimumOfThe24Neighbourhood) {
  // 7 x 7, all unknown except three cells. Worked by hand:
  //  - (3,3) = 0 sees (1,1)=50, (3,5)=40, (5,5)=60 within its 5 x 5 window -> 40.
  //  - (0,0) sees only (1,1)=50 -> 50.  (6,0) sees nothing positive within 2 cells -> stays 0.
  //  - known cells are unchanged.
  constexpr int kN = 7;
  std::vector<float> src(kN * kN, 0.0f), dst(kN * kN, -1.0f), scratch(kN * kN);
  const auto at = [](int r, int c) { return static_cast<std::size_t>(r * kN + c); };
  src[at(1, 1)] = 50.0f;
  src[at(3, 5)] = 40.0f;
  src[at(5, 5)] = 60.0f;
  dilate_unknown(src, kN, kN, scratch, dst);
  EXPECT_EQ(dst[at(3, 3)], 40.0f);
  EXPECT_EQ(dst[at(0, 0)], 50.0f);
  EXPECT_EQ(dst[at(6, 0)], 0.0f);
  EXPECT_EQ(dst[at(1, 1)], 50.0f);
  EXPECT_EQ(dst[at(5, 5)], 60.0f);
  EXPECT_EQ(dst[at(5, 3)], 40.0f);  // sees 40 at (3,5) and 60 at (5,5): the minimum
  EXPECT_EQ(dst[at(6, 6)], 60.0f);
}

TEST(GroundModel, ExtremumFilterOfEquation7ReplacesOnlyLocalExtrema) {
  constexpr int kN = 15;
  const auto at = [](int r, int c) { return static_cast<std::size_t>(r * kN + c); };
  std::vector<float> src(kN * kN, 0.0f), dst(kN * kN);
  // Centre (7,7) = 200 with cross neighbours at +-3, +-7: six of 100, one 130, one 160. Centre is the maximum.
  // v_ave = 111.25; weights (|v - 111.25| + 1e-3)^-2 give 102.1824 (worked out by hand with a calculator).
  src[at(7, 7)] = 200.0f;
  for (int a : {-7, -3, 3, 7}) {
    src[at(7, 7 + a)] = 100.0f;
    src[at(7 + a, 7)] = 100.0f;
  }
  src[at(7, 14)] = 130.0f;
  src[at(14, 7)] = 160.0f;
  extremum_filter(src, kN, kN, 3, 7, dst);
  EXPECT_NEAR(dst[at(7, 7)], 102.1824f, 1e-3f);

  // A cell between its neighbours' values is kept.
  std::vector<float> mid(kN * kN, 0.0f), out(kN * kN);
  mid[at(7, 7)] = 105.0f;
  mid[at(7, 4)] = 100.0f;
  mid[at(7, 10)] = 110.0f;
  extremum_filter(mid, kN, kN, 3, 7, out);
  EXPECT_EQ(out[at(7, 7)], 105.0f);
  // Unknown cells stay unknown.
  EXPECT_EQ(out[at(0, 0)], 0.0f);
}

TEST(GroundModel, PointLabelsOfEquation4) {
  Cloud c;
  c.add(0.05f, 0.05f, 0.10f);  // |0.0 - 0.10| < 0.15: ground
  c.add(0.06f, 0.05f, 0.20f);  // 0.20 >= 0.15: obstacle
  c.add(0.25f, 0.25f, 0.00f);  // cell without a model: obstacle
  c.add_missing();
  std::vector<int32_t> pixel_cell{kTiny.index(1, 1), kTiny.index(1, 1), kTiny.index(2, 2), -1};
  std::vector<float> g(kTiny.cells(), 0.0f);
  g[static_cast<std::size_t>(kTiny.index(1, 1))] = g_from_height(0.0f, 5.0f);
  std::vector<uint8_t> label(4);
  std::vector<uint16_t> ng(kTiny.cells()), no(kTiny.cells());
  EXPECT_EQ(label_points(c.view(), pixel_cell, g, GroundModelParams{}, label, ng, no), 1);
  EXPECT_EQ(label[0], static_cast<uint8_t>(PointLabel::kGround));
  EXPECT_EQ(label[1], static_cast<uint8_t>(PointLabel::kObstacle));
  EXPECT_EQ(label[2], static_cast<uint8_t>(PointLabel::kObstacle));
  EXPECT_EQ(label[3], static_cast<uint8_t>(PointLabel::kNone));
  EXPECT_EQ(ng[static_cast<std::size_t>(kTiny.index(1, 1))], 1);
  EXPECT_EQ(no[static_cast<std::size_t>(kTiny.index(1, 1))], 1);
}

TEST(GroundModel, StepsMarkTheHigherSideOfAKerb) {
  // One row of 7 cells: 0, 0, 0, 0.15, 0.15, 0.15, 0.15 m. The rise of 0.15 between cells 2 and 3 exceeds 0.06 m:
  // cell 3 (higher) is marked, cell 2 (lower) is not; pairs two apart (1,3) and (2,4) differ by 0.15 > 0.09 m and
  // mark the cells more than 0.045 m above their lower end: 3 and 4. Cells 5 and 6 are in no such pair.
  const GroundModelParams p;
  std::vector<float> g{g_from_height(0.0f, 5.0f),  g_from_height(0.0f, 5.0f),  g_from_height(0.0f, 5.0f),
                       g_from_height(0.15f, 5.0f), g_from_height(0.15f, 5.0f), g_from_height(0.15f, 5.0f),
                       g_from_height(0.15f, 5.0f)};
  std::vector<uint8_t> step(7);
  mark_steps(g, 1, 7, p, step);
  EXPECT_EQ(step, (std::vector<uint8_t>{0, 0, 0, 1, 1, 0, 0}));
  // A kerb face cell half way up (0.07 m) between road and sidewalk is marked too: pair (1,3) differs by 0.15 and
  // cells 2 (0.07) and 3 (0.15) stand above 0.045; no pair involving cell 4 differs by more than its threshold.
  std::vector<float> ramp{g_from_height(0.0f, 5.0f), g_from_height(0.0f, 5.0f), g_from_height(0.07f, 5.0f),
                          g_from_height(0.15f, 5.0f), g_from_height(0.15f, 5.0f)};
  std::vector<uint8_t> ramp_step(5);
  mark_steps(ramp, 1, 5, p, ramp_step);
  EXPECT_EQ(ramp_step, (std::vector<uint8_t>{0, 0, 1, 1, 0}));
}

}  // namespace
}  // namespace drivable::pipeline
