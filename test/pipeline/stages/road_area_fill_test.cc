// fill_within_reach against the per-cell test it replaces (area[c] = distance_m[c] <= reach[bin[c]]), and the box
// it computes in, on grids with the vehicle centred and off-centre and reach tables of every kind.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/road_area_fill.h"

namespace drivable::pipeline {
namespace {

std::vector<uint8_t> every_cell(const PolarLut& lut, const std::vector<float>& reach) {
  std::vector<uint8_t> area(lut.distance_m.size());
  for (std::size_t c = 0; c < area.size(); ++c) area[c] = lut.distance_m[c] <= reach[lut.bin[c]] ? 1 : 0;
  return area;
}

// A reach per bin: mostly a few metres, some far, some zero, some exactly the distance of a cell of the bin (the
// boundary case of <=), and optionally one non-finite entry.
std::vector<float> random_reach(const PolarLut& lut, std::mt19937& rng, float max_m) {
  std::uniform_real_distribution<float> metres(0.0f, max_m);
  std::uniform_int_distribution<int> kind(0, 9);
  std::uniform_int_distribution<std::size_t> any_cell(0, lut.distance_m.size() - 1);
  std::vector<float> reach(static_cast<std::size_t>(lut.bins));
  for (auto& r : reach) r = kind(rng) == 0 ? 0.0f : metres(rng);
  for (int k = 0; k < lut.bins / 4; ++k) {
    const std::size_t c = any_cell(rng);
    reach[lut.bin[c]] = lut.distance_m[c];
  }
  return reach;
}

struct Case {
  GridShape grid;
  int bins;
};

TEST(RoadAreaFill, EqualsThePerCellTestOnRandomReachTables) {
  const Case cases[] = {{GridShape{120, 90, 0.2f, 60, 45}, 720},
                        {GridShape{75, 130, 0.4f, 10, 100}, 360},  // vehicle near a corner
                        {GridShape{31, 17, 0.5f, 0, 16}, 36},      // vehicle on the edge
                        {GridShape{64, 64, 0.2f, 32, 32}, 7}};     // bins that do not divide a quadrant
  std::mt19937 rng(7);
  int cells_set = 0;
  for (const Case& k : cases) {
    PolarLut lut;
    lut.build(k.grid, k.bins);
    for (const float max_m : {1.0f, 5.0f, 30.0f, 500.0f}) {
      for (int trial = 0; trial < 20; ++trial) {
        const std::vector<float> reach = random_reach(lut, rng, max_m);
        std::vector<uint8_t> area(k.grid.cells(), 7);  // stale content everywhere
        fill_within_reach(k.grid, lut, reach, area);
        const std::vector<uint8_t> expected = every_cell(lut, reach);
        ASSERT_EQ(area, expected) << "grid " << k.grid.rows << " x " << k.grid.cols << ", reach up to " << max_m;
        for (const uint8_t v : expected) cells_set += v;
      }
    }
  }
  EXPECT_GT(cells_set, 0);  // the tables did reach cells
}

TEST(RoadAreaFill, CellsInTheirBinsHiddenIntervalAreLeftOut) {
  // E27: per bin an interval (near, far) of distances that is not filled; far <= near is no interval.
  const GridShape g{120, 90, 0.2f, 60, 45};
  PolarLut lut;
  lut.build(g, 72);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> metres(0.0f, 12.0f);
  int left_out = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<float> reach = random_reach(lut, rng, 12.0f);
    std::vector<float> near(72), far(72);
    for (std::size_t b = 0; b < 72; ++b) {
      near[b] = metres(rng);
      far[b] = b % 5 == 0 ? -1.0f : metres(rng);  // some none, some empty (far <= near)
    }
    std::vector<uint8_t> area(g.cells(), 7);
    fill_within_reach(g, lut, reach, area, near, far);
    std::vector<uint8_t> expected = every_cell(lut, reach);
    for (std::size_t c = 0; c < expected.size(); ++c) {
      const float d = lut.distance_m[c];
      const std::size_t b = lut.bin[c];
      if (expected[c] && d > near[b] && d < far[b]) expected[c] = 0, ++left_out;
    }
    ASSERT_EQ(area, expected) << "trial " << trial;
  }
  EXPECT_GT(left_out, 0);
}

TEST(RoadAreaFill, NonFiniteOrNegativeReachGivesThePerCellResult) {
  const GridShape g{50, 60, 0.2f, 25, 30};
  PolarLut lut;
  lut.build(g, 72);
  for (const float odd : {std::numeric_limits<float>::infinity(), std::numeric_limits<float>::quiet_NaN(), -3.0f,
                          2e6f, 0.0f}) {
    std::vector<float> reach(72, 2.0f);
    reach[5] = odd;
    std::vector<uint8_t> area(g.cells(), 1);
    fill_within_reach(g, lut, reach, area);
    EXPECT_EQ(area, every_cell(lut, reach)) << "reach " << odd;
  }
}

TEST(RoadAreaFill, BoxHoldsEveryPassingCellAndNotMuchMore) {
  const GridShape g{200, 200, 0.2f, 100, 100};
  PolarLut lut;
  lut.build(g, 720);
  // 3 m everywhere, 15 m in the bins of the +x axis: the box reaches 15 m ahead, about 3 m to the other sides.
  std::vector<float> reach(720, 3.0f);
  for (int b = 0; b < 4; ++b) reach[static_cast<std::size_t>(b)] = reach[static_cast<std::size_t>(719 - b)] = 15.0f;
  const CellBox box = reach_box(g, reach);
  const std::vector<uint8_t> area = every_cell(lut, reach);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      if (!area[static_cast<std::size_t>(g.index(r, c))]) continue;
      EXPECT_TRUE(r >= box.row0 && r < box.row1 && c >= box.col0 && c < box.col1) << r << ", " << c;
    }
  }
  EXPECT_GE(box.row1, g.vehicle_row + 75);  // 15 m ahead
  EXPECT_LE(box.row1, g.vehicle_row + 80);
  EXPECT_GE(box.row0, g.vehicle_row - 20);  // 3 m behind, plus the slack
  EXPECT_LE(box.col1, g.vehicle_col + 20);
  EXPECT_GE(box.col0, g.vehicle_col - 20);
}

TEST(RoadAreaFill, NonFiniteReachGivesTheWholeGrid) {
  const GridShape g{40, 30, 0.2f, 20, 15};
  std::vector<float> reach(36, 1.0f);
  reach[3] = std::numeric_limits<float>::infinity();
  const CellBox box = reach_box(g, reach);
  EXPECT_EQ(box.row0, 0);
  EXPECT_EQ(box.row1, g.rows);
  EXPECT_EQ(box.col0, 0);
  EXPECT_EQ(box.col1, g.cols);
}

}  // namespace
}  // namespace drivable::pipeline
