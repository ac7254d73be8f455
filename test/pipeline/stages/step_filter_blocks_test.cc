// drop_radial_fill_steps (step_filter.h) skips sixteen unmarked cells per compare: on random models with sparse and
// dense marks, in boxes whose edges fall inside and outside those blocks, it clears exactly the marks a cell-by-cell
// reading of the header's contract clears.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include "pipeline/stages/step_filter.h"

namespace drivable::pipeline {
namespace {

// The contract, one cell at a time over the whole box: a mark without returns (or with returns inside the +-11 degree
// cone ahead / behind) is cleared unless its height steps against a tangential neighbour or the cell two apart.
int contract_clears(const std::vector<float>& g, const std::vector<uint16_t>& points, const GridShape& grid,
                    const CellBox& box, const GroundModelParams& p, std::vector<uint8_t>& step) {
  const float limit1 = p.max_step_m * 255.0f / p.height_limit_m, limit2 = p.max_step2_m * 255.0f / p.height_limit_m;
  const auto value = [&](int r, int c) { return grid.contains(r, c) ? g[static_cast<std::size_t>(grid.index(r, c))] : 0.0f; };
  const auto differs = [](float a, float b, float limit) { return a > 0.0f && b > 0.0f && std::abs(a - b) > limit; };
  int cleared = 0;
  for (int r = box.row0; r < box.row1; ++r)
    for (int c = box.col0; c < box.col1; ++c) {
      const auto i = static_cast<std::size_t>(grid.index(r, c));
      if (step[i] == 0) continue;
      const int dx = std::abs(r - grid.vehicle_row), dy = std::abs(c - grid.vehicle_col);
      if (points[i] != 0 && dx < 5 * dy) continue;
      const bool along_column = dx >= dy;
      const int tr = along_column ? 0 : 1, tc = along_column ? 1 : 0;
      const float h = g[i];
      bool kerb = false;
      for (int k : {-1, 1}) {
        kerb = kerb || differs(h, value(r + k * tr, c + k * tc), limit1) ||
               differs(h, value(r + 2 * k * tr, c + 2 * k * tc), limit2);
      }
      if (kerb) continue;
      step[i] = 0;
      ++cleared;
    }
  return cleared;
}

TEST(StepFilterBlocks, ClearsTheMarksOfTheCellByCellContractForSparseAndDenseMarks) {
  const GridShape grid{61, 83, 0.2f, 30, 40};
  const GroundModelParams p;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int total_cleared = 0, total_kept = 0;
  for (const float density : {0.01f, 0.2f, 0.9f}) {
    for (const CellBox box : {CellBox::whole(grid), CellBox{3, 58, 5, 77}, CellBox{10, 20, 17, 34}, CellBox{0, 61, 1, 16}}) {
      std::vector<float> g(grid.cells());
      std::vector<uint16_t> points(grid.cells());
      std::vector<uint8_t> step(grid.cells(), 0);
      for (std::size_t i = 0; i < grid.cells(); ++i) {
        // Heights on a few levels 0.05 m apart (some pairs step, most do not), some unknown cells.
        g[i] = u(rng) < 0.1f ? 0.0f : g_from_height(0.05f * static_cast<float>(static_cast<int>(u(rng) * 3.0f)), p.height_limit_m);
        points[i] = u(rng) < 0.5f ? 0 : 2;
      }
      for (int r = box.row0; r < box.row1; ++r)
        for (int c = box.col0; c < box.col1; ++c) step[static_cast<std::size_t>(grid.index(r, c))] = u(rng) < density ? 1 : 0;
      std::vector<uint8_t> expected = step;
      const int want = contract_clears(g, points, grid, box, p, expected);
      EXPECT_EQ(drop_radial_fill_steps(g, points, grid, box, p, step), want);
      EXPECT_EQ(step, expected);
      total_cleared += want;
      for (uint8_t s : expected) total_kept += s;
    }
  }
  EXPECT_GT(total_cleared, 0);  // both outcomes were compared
  EXPECT_GT(total_kept, 0);
}

}  // namespace
}  // namespace drivable::pipeline
