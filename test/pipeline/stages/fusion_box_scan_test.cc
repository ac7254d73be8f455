// move_previous finds the box of the previous area sixteen bytes at a time (fusion.cc): areas of a single cell or a
// short run at every position of a row (block edges, row ends, rows wider and narrower than sixteen) must move as
// the cell-by-cell transform moves them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "pipeline/stages/fusion.h"

namespace drivable::pipeline {
namespace {

std::vector<uint8_t> reference_move(const std::vector<uint8_t>& previous, const GridShape& grid, const PlanarMotion& m) {
  std::vector<uint8_t> out(grid.cells(), 0);
  const float c = static_cast<float>(std::cos(m.yaw)), s = static_cast<float>(std::sin(m.yaw));
  const float inv = 1.0f / grid.cell_m;
  for (int r = 0; r < grid.rows; ++r)
    for (int col = 0; col < grid.cols; ++col) {
      const float x = grid.centre_x(r), y = grid.centre_y(col);
      const float px = c * x - s * y + static_cast<float>(m.x), py = s * x + c * y + static_cast<float>(m.y);
      const int qr = static_cast<int>(std::floor(px * inv)) + grid.vehicle_row;
      const int qc = static_cast<int>(std::floor(py * inv)) + grid.vehicle_col;
      out[static_cast<std::size_t>(grid.index(r, col))] =
          grid.contains(qr, qc) ? previous[static_cast<std::size_t>(grid.index(qr, qc))] : uint8_t{0};
    }
  return out;
}

TEST(FusionBoxScan, SingleCellsAndShortRunsAnywhereInARowMove) {
  const PlanarMotion motion{0.3, -0.2, 0.05};
  for (const int cols : {7, 16, 37, 70}) {
    const GridShape grid{9, cols, 0.2f, 4, cols / 2};
    for (int first = 0; first < cols; ++first) {
      for (const int length : {1, 3}) {
        std::vector<uint8_t> previous(grid.cells(), 0), moved(grid.cells(), 9);
        for (int c = first; c < std::min(cols, first + length); ++c) previous[static_cast<std::size_t>(grid.index(5, c))] = 1;
        move_previous(previous, grid, motion, moved);
        ASSERT_EQ(moved, reference_move(previous, grid, motion)) << cols << " cols, run at " << first;
      }
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline
