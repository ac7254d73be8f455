#include "pipeline/stages/elevation_map.h"

#include <algorithm>
#include <limits>

namespace drivable::pipeline {

int project_points(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                   const CellStats& stats) noexcept {
  std::fill(stats.min_z.begin(), stats.min_z.end(), std::numeric_limits<float>::infinity());
  std::fill(stats.max_z.begin(), stats.max_z.end(), -std::numeric_limits<float>::infinity());
  std::fill(stats.points.begin(), stats.points.end(), uint16_t{0});
  int inside = 0;
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(points.range_m[i] > 0.0f)) {
      pixel_cell[i] = -1;
      continue;
    }
    const int cell = grid.cell_of(points.x[i], points.y[i]);
    pixel_cell[i] = cell;
    if (cell < 0) continue;
    const auto c = static_cast<std::size_t>(cell);
    const float z = points.z[i];
    stats.min_z[c] = std::min(stats.min_z[c], z);
    stats.max_z[c] = std::max(stats.max_z[c], z);
    if (stats.points[c] != std::numeric_limits<uint16_t>::max()) ++stats.points[c];
    ++inside;
  }
  return inside;
}

void classify_cells(const CellStats& stats, float obstacle_spread_m, std::span<uint8_t> cell_state) noexcept {
  const std::size_t n = cell_state.size();
  for (std::size_t c = 0; c < n; ++c) {
    CellState s = CellState::kUnknown;
    if (stats.points[c] > 0) {
      s = (stats.max_z[c] - stats.min_z[c] > obstacle_spread_m) ? CellState::kObstacle : CellState::kGround;
    }
    cell_state[c] = static_cast<uint8_t>(s);
  }
}

}  // namespace drivable::pipeline
