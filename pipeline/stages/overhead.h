// Overhead structure (extension E7, docs/perception.md): bridges, gantries and branches that the vehicle passes under
// are not obstacles. A point is overhead when it stands more than `clearance_m` above the lowest point of its cell
// (for the Max-Min spread) or above the ground model of its cell (for the obstacle-point count of choice 6).
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {

// Side of the square blocks drop_overhead_cells compares a cell with (cells; 8 x 0.2 m = 1.6 m).
inline constexpr int kOverheadBlockCells = 8;  // a power of two
[[nodiscard]] constexpr std::size_t overhead_blocks(const GridShape& grid) noexcept {
  return static_cast<std::size_t>((grid.rows + kOverheadBlockCells - 1) / kOverheadBlockCells) *
         static_cast<std::size_t>((grid.cols + kOverheadBlockCells - 1) / kOverheadBlockCells);
}

// Extension E9 (docs/perception.md): a cell whose lowest point stands more than `clearance_m` above the lowest point
// of the cells around it (the 3 x 3 blocks of kOverheadBlockCells around its block: 1.6 to 4.8 m away) holds only
// structure the vehicle passes under (the underside of a gantry, a canopy) and no ground: its statistics are reset to
// empty and its points leave the map (pixel_cell = -1; the ground stage labels them from their range-map column).
// `block_min` is scratch of 2 * overhead_blocks(grid) entries. Returns the cells dropped.
int drop_overhead_cells(const GridShape& grid, float clearance_m, const PointsView& points,
                        std::span<int32_t> pixel_cell, const CellStats& stats, std::span<float> block_min) noexcept;

// Recomputes stats.max_z of every cell that has points from its points no higher than min_z + clearance_m, so the
// Max-Min spread sees only what the vehicle could hit. Returns the overhead points left out.
int clip_overhead_spread(const PointsView& points, std::span<const int32_t> pixel_cell, float clearance_m,
                         const CellStats& stats) noexcept;

// What drop_and_clip_overhead did: the returns of drop_overhead_cells and of clip_overhead_spread.
struct OverheadResult {
  int dropped_cells = 0;
  int overhead_points = 0;
};

// drop_overhead_cells followed by clip_overhead_spread, for stats that are empty outside `box` (project_points_box's
// `occupied`): the same pixel_cell and stats. Per cell instead of per point: the block minima are the minima of the
// cells' minima, the drop is decided per cell, and the spread is clipped only in cells whose max - min exceeds
// clearance_m (in the others no point is above min + clearance_m, so clip_overhead_spread leaves max_z as it is);
// one pass over the points then, only when a cell was dropped or clipped. `block_min` as in drop_overhead_cells;
// `tall` is one byte per cell, 0 on entry and on return.
OverheadResult drop_and_clip_overhead(const GridShape& grid, const CellBox& box, float clearance_m,
                                      const PointsView& points, std::span<int32_t> pixel_cell, const CellStats& stats,
                                      std::span<float> block_min, std::span<uint8_t> tall) noexcept;

// Obstacle points (PointLabel::kObstacle) more than clearance_m above the ground model of their cell (G > 0) are
// taken out of cell_obstacle_points; they keep their label. Returns the points taken out.
int discount_overhead_obstacles(const PointsView& points, std::span<const int32_t> pixel_cell,
                                std::span<const float> g, const GroundModelParams& model, float clearance_m,
                                std::span<const uint8_t> point_label,
                                std::span<uint16_t> cell_obstacle_points) noexcept;

}  // namespace drivable::pipeline
