// Projection of the points onto the elevation map (double-projection paper, Section 2.1, Eq. 2) and the
// Max-Min classification of its cells into obstacle, ground and unknown cells.
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/front_simd.h"
#include "pipeline/stages/perception_buffers.h"

namespace drivable::pipeline {

// Layer 0 of a range image (or its levelled copy): metres, vehicle/level frame, x forward, y left, z up.
// A pixel has a return when range_m > 0.
struct PointsView {
  std::span<const float> x, y, z, range_m;
  [[nodiscard]] std::size_t size() const noexcept { return range_m.size(); }
};

// Min / max height and point count per cell; the caller owns the storage (PerceptionBuffers).
struct CellStats {
  std::span<float> min_z, max_z;
  std::span<uint16_t> points;
};

// Eq. 2: bins every return into its cell. pixel_cell[i] = cell index or -1 (no return or outside the grid).
// Resets `stats` first. Returns the number of points that fell inside the grid.
int project_points(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                   const CellStats& stats) noexcept;

// project_points for stats that are empty outside `clear` (the box the last scan left): resets only that box, and
// sets `occupied` to the bounding box of the cells the points fell into (empty when none did). Same pixel_cell and
// stats as project_points.
int project_points_box(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                       const CellStats& stats, const CellBox& clear, CellBox& occupied) noexcept;
// project_points_box with the kernel `simd` (front_simd.h; the other one uses the best): every kernel gives the same
// pixel_cell, stats and box bit for bit.
int project_points_box(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                       const CellStats& stats, const CellBox& clear, CellBox& occupied, FrontSimd simd) noexcept;

// Max-Min elevation map: a cell whose max - min height exceeds `obstacle_spread_m` is an obstacle cell, other cells
// with points are ground cells, cells without points are unknown (CellState values).
void classify_cells(const CellStats& stats, float obstacle_spread_m, std::span<uint8_t> cell_state) noexcept;

// classify_cells for stats that are empty outside `box` and a cell_state that is 0 outside `previous`: classifies
// the cells of `box` and sets those of `previous` outside it to kUnknown (what classify_cells gives there).
void classify_cells_box(const CellStats& stats, float obstacle_spread_m, const GridShape& grid, const CellBox& box,
                        const CellBox& previous, std::span<uint8_t> cell_state) noexcept;

}  // namespace drivable::pipeline
