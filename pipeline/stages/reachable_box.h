// The reachable-area passes of reachable_area.h restricted to a box of half-resolution cells (a scan of a street
// between walls fills a few percent of the grid). Each box pass computes, inside its box, exactly what the
// whole-grid pass computes, provided the set cells of its inputs lie where its contract says; outside the box it
// writes nothing (unless it says otherwise), so the box's cells are the only ones that are valid afterwards.
// Readers of a box pass's output must stay in the same box. Why the stage's box holds: docs/perception.md, "Time
// budget per stage", session 5.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/polar.h"

namespace drivable::pipeline {

// The smallest box holding both (either may be empty).
[[nodiscard]] CellBox box_union(const CellBox& a, const CellBox& b) noexcept;
// The half-resolution cells that a box of full cells touches (GridShape::half: half cell = full cells 2h, 2h + 1).
[[nodiscard]] CellBox half_box(const CellBox& full, const GridShape& half_grid) noexcept;
// The full cells of a box of half cells.
[[nodiscard]] CellBox full_box(const CellBox& half, const GridShape& full_grid) noexcept;

// How far (cells, each direction) line_mask's set cells can lie outside the box of the ground cells and the vehicle
// cell: a cell is in when a ground cell at least as far away lies in a bin of its span, so its centre is within
// 2 * half diagonal + d * (2 * bin + 2 * atan error) of the line to that ground cell (d = distance of the grid's
// farthest cell centre); one cell more for rounding.
[[nodiscard]] int line_mask_margin(const GridShape& grid, const PolarLut& lut) noexcept;

// Floats of the circular range-maximum table line_mask_box needs for `bins` azimuth bins (log2(bins) + 1 levels of
// 2 * bins entries).
[[nodiscard]] std::size_t line_mask_table_size(int bins) noexcept;

// line_mask on the cells of `box`: the same mask there, when `ground` is 0 outside `box`. Each cell's span of bins is
// one query of a range-maximum table (`table`, line_mask_table_size(lut.bins) floats) instead of a loop over the span:
// "some bin reaches at least as far" is "the bins' maximum does", exactly, for the distances and -1 it holds.
// `lut` is built for `grid`.
void line_mask_box(std::span<const uint8_t> ground, const PolarLut& lut, const GridShape& grid, const CellBox& box,
                   std::span<float> table, std::span<uint8_t> mask) noexcept;

// close_mask on the cells of `box`: the same result there, when no set cell of `mask` lies outside `box` or on its
// border rows and columns other than those at the grid's edge (so nothing the dilation sets falls outside the box).
// `scratch` has close_mask_box_scratch(grid) entries (one per cell plus two rows).
[[nodiscard]] constexpr std::size_t close_mask_box_scratch(const GridShape& g) noexcept {
  return static_cast<std::size_t>(g.rows + 2) * static_cast<std::size_t>(g.cols);
}
void close_mask_box(std::span<uint8_t> mask, const GridShape& grid, const CellBox& box,
                    std::span<uint8_t> scratch) noexcept;

// The full-resolution inputs on the cells of `box`: ground[c] = 1 where cell_state[c] is kGround, blocked[c] = 1 where
// the cell is an obstacle or a step cell (the obstacles of the reachable area), else 0.
void reach_inputs_box(std::span<const uint8_t> cell_state, std::span<const uint8_t> obstacle_cell,
                      std::span<const uint8_t> step_cell, const GridShape& grid, const CellBox& box,
                      std::span<uint8_t> ground, std::span<uint8_t> blocked) noexcept;

// OR over each 2 x 2 block of `full` into the cells of `half_box` (downsample_any there).
void downsample_any_box(std::span<const uint8_t> full, const GridShape& full_grid, std::span<uint8_t> half,
                        const GridShape& half_grid, const CellBox& half_box) noexcept;

// Bresenham line between two cells (both inside the grid), every cell on it set: close_obstacles' closing lines.
void draw_line(int r0, int c0, int r1, int c1, int cols, std::span<uint8_t> out) noexcept;

// close_obstacles on the cells of `box`, when `obstacle` is 0 outside it: the same clusters (seeds in the same
// row-major order), the same lines; `closed` and `visited` are written in the box only.
int close_obstacles_box(std::span<const uint8_t> obstacle, const GridShape& grid, const CellBox& box,
                        std::span<const std::pair<int, int>> offsets, std::span<uint8_t> visited,
                        std::span<int32_t> queue, std::span<uint8_t> closed) noexcept;

// forward_flood_fill on the cells of `box`, when `mask` is 0 outside it and the box holds the vehicle cell (else
// nothing is reachable, as on the whole grid when the vehicle is off it): the same fill in the same order;
// `reachable` is written in the box only.
int forward_flood_fill_box(std::span<const uint8_t> mask, std::span<const uint8_t> closed, const GridShape& grid,
                           const CellBox& box, std::span<int32_t> queue, std::span<uint8_t> reachable) noexcept;

// upsample writing the WHOLE full grid: 0 outside the full cells of `half_box` (where `half` is taken as 0),
// nearest neighbour inside.
void upsample_box(std::span<const uint8_t> half, const GridShape& half_grid, const CellBox& half_box,
                  std::span<uint8_t> full, const GridShape& full_grid) noexcept;

// grow_reachable_edges on the full cells of `box`, when no cell outside `box` can join: each is outside the mask or
// more than `passes` 4-steps from every reachable cell, and none is reachable. `blocked` is read in the box,
// closed_half and obstacle_half on its half cells.
void grow_reachable_edges_box(std::span<uint8_t> reachable, std::span<const uint8_t> mask,
                              std::span<const uint8_t> blocked, std::span<const uint8_t> closed_half,
                              std::span<const uint8_t> obstacle_half, const GridShape& full_grid,
                              const GridShape& half_grid, const CellBox& box, int passes,
                              std::span<uint8_t> scratch) noexcept;

}  // namespace drivable::pipeline
