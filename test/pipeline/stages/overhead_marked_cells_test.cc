// drop_and_clip_overhead (overhead.h) marks its dropped and clipped cells and visits only the points of marked
// cells (within the range of their indices): with 0 to 12 such cells, their points spread over the whole scan, it
// must give the pixel cells and statistics of drop_overhead_cells followed by clip_overhead_spread.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/overhead.h"

namespace drivable::pipeline {
namespace {

TEST(OverheadMarkedCells, DropAndClipEqualsTheTwoPointPassesForFewAndManyMarkedCells) {
  const GridShape g{40, 40, 0.2f, 10, 20};
  constexpr float kClearance = 2.5f;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> cell_row(0, g.rows - 1), cell_col(0, g.cols - 1);
  for (int special = 0; special <= 12; ++special) {
    std::vector<float> x, y, z, range;
    const auto add = [&](int r, int c, float height) {
      x.push_back((static_cast<float>(r - g.vehicle_row) + 0.25f + 0.5f * u(rng)) * g.cell_m);
      y.push_back((static_cast<float>(c - g.vehicle_col) + 0.25f + 0.5f * u(rng)) * g.cell_m);
      z.push_back(height);
      range.push_back(u(rng) < 0.05f ? 0.0f : 10.0f);
    };
    for (int k = 0; k < 3000; ++k) {  // ground everywhere but on row 20
      const int r = cell_row(rng);
      add(r == 20 ? 21 : r, cell_col(rng), 0.05f * u(rng));
    }
    // Cells 2 apart along row 20: even ones tall (a pole: ground and points up to 4 m), odd ones overhead only (a
    // canopy 3 m up, dropped); each gets points at random places of the scan.
    for (int s = 0; s < special; ++s) {
      for (int k = 0; k < 12; ++k) {
        const float pole[3] = {0.02f, 1.0f + u(rng), 3.0f + u(rng)};  // ground, below and above the clearance
        const float height = s % 2 == 0 ? pole[k % 3] : 3.0f + 0.1f * u(rng);
        add(20, 2 * s + 4, height);
      }
    }
    std::vector<std::size_t> order(x.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<float> sx, sy, sz, sr;
    for (std::size_t i : order) sx.push_back(x[i]), sy.push_back(y[i]), sz.push_back(z[i]), sr.push_back(range[i]);
    const PointsView points{sx, sy, sz, sr};
    std::vector<float> mn(g.cells()), mx(g.cells());
    std::vector<uint16_t> count(g.cells());
    std::vector<int32_t> cell(sx.size());
    CellBox occupied;
    project_points_box(points, g, cell, CellStats{mn, mx, count}, CellBox::whole(g), occupied);
    std::vector<float> mn2 = mn, mx2 = mx;
    std::vector<uint16_t> count2 = count;
    std::vector<int32_t> cell2 = cell;
    std::vector<float> scratch(2 * overhead_blocks(g)), scratch2(scratch.size());
    const int dropped = drop_overhead_cells(g, kClearance, points, cell2, CellStats{mn2, mx2, count2}, scratch2);
    const int overhead = clip_overhead_spread(points, cell2, kClearance, CellStats{mn2, mx2, count2});
    std::vector<uint8_t> tall(g.cells(), 0);
    const OverheadResult r = drop_and_clip_overhead(g, occupied, kClearance, points, cell, CellStats{mn, mx, count},
                                                    scratch, tall);
    EXPECT_EQ(r.dropped_cells, dropped) << special;
    EXPECT_EQ(r.overhead_points, overhead) << special;
    EXPECT_EQ(cell, cell2) << special;
    EXPECT_EQ(mn, mn2) << special;
    EXPECT_EQ(mx, mx2) << special;
    EXPECT_EQ(count, count2) << special;
    EXPECT_TRUE(std::all_of(tall.begin(), tall.end(), [](uint8_t t) { return t == 0; }));
    EXPECT_EQ(dropped, special / 2) << special;  // the canopy cells, so both kinds were there to compare
    if (special > 0) {
      EXPECT_GT(overhead, 0);
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline
