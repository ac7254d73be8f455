// Reachable area (double-projection paper, Section 3.1 and its appendix): the search mask from lines between the
// vehicle cell and every ground cell, dilated and eroded; obstacle clustering and closing at d_th on the
// half-resolution grid; the forward flood fill from the vehicle cell; upsampling to the full grid.
// Where the paper's appendix leaves the algorithms open the choices are in docs/perception.md.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/polar.h"

namespace drivable::pipeline {

// OR over each 2 x 2 block of `full` (nonzero = set) into `half`.
void downsample_any(std::span<const uint8_t> full, const GridShape& full_grid, std::span<uint8_t> half,
                    const GridShape& half_grid) noexcept;

// Nearest-neighbour upsampling: each full cell takes its 2 x 2 block's half cell.
void upsample(std::span<const uint8_t> half, const GridShape& half_grid, std::span<uint8_t> full,
              const GridShape& full_grid) noexcept;

// Step 1: the union of the lines from the vehicle to every cell with ground[c] != 0, computed per azimuth bin with
// the polar table: a cell is in when one of the bins it spans has a ground cell at least as far away.
// `boundary` has lut.bins entries.
void line_mask(std::span<const uint8_t> ground, const PolarLut& lut, std::span<float> boundary,
               std::span<uint8_t> mask) noexcept;

// Binary 3 x 3 dilation followed by 3 x 3 erosion (closing) in place; `scratch` has one entry per cell.
void close_mask(std::span<uint8_t> mask, int rows, int cols, std::span<uint8_t> scratch) noexcept;

// Offsets (dr, dc) with 0 < dr^2 + dc^2 < radius_cells^2: the neighbours closer than d_th.
std::vector<std::pair<int, int>> disc_offsets(float radius_cells);
// The same into preallocated storage (no allocation): returns how many were written; stops when `out` is full.
std::size_t fill_disc_offsets(float radius_cells, std::span<std::pair<int, int>> out) noexcept;

// Step 2: distance-based clustering of the obstacle cells (a cell joins the cluster of any cell closer than d_th,
// which becomes its parent) and closing by drawing the line from every cell to its parent. `closed` receives the
// obstacles plus the lines; `visited` and `queue` are scratch (one entry per cell). Returns the number of clusters.
int close_obstacles(std::span<const uint8_t> obstacle, const GridShape& grid,
                    std::span<const std::pair<int, int>> offsets, std::span<uint8_t> visited,
                    std::span<int32_t> queue, std::span<uint8_t> closed) noexcept;

// Step 3: forward flood fill from the vehicle cell over cells inside `mask` and not in `closed`, 4-connected, where a
// step may never bring the fill closer to the vehicle (it only spreads outward, so it does not wrap around an
// obstacle into the area hidden behind it). The start cell is entered even when it is closed.
// `queue` is scratch (one entry per cell). Returns the number of reachable cells.
int forward_flood_fill(std::span<const uint8_t> mask, std::span<const uint8_t> closed, const GridShape& grid,
                       std::span<int32_t> queue, std::span<uint8_t> reachable) noexcept;

// Extension E16 (docs/perception.md): the half-resolution fill loses up to a half cell at every obstacle (a half
// cell with one obstacle cell is closed whole). `passes` times, a full cell joins `reachable` when a 4-neighbour is
// reachable, it lies in `mask`, it is not `blocked` (obstacle or step cell) and its half cell is not a closing line
// (closed but not an obstacle: lines drawn between obstacle clusters stay shut). `reachable`, `mask` and `blocked`
// hold 0 or 1. `scratch` has one entry per full cell
// plus two rows (grow_edges_scratch).
[[nodiscard]] constexpr std::size_t grow_edges_scratch(const GridShape& g) noexcept {
  return static_cast<std::size_t>(g.rows + 2) * static_cast<std::size_t>(g.cols);
}
void grow_reachable_edges(std::span<uint8_t> reachable, std::span<const uint8_t> mask, std::span<const uint8_t> blocked,
                          std::span<const uint8_t> closed_half, std::span<const uint8_t> obstacle_half,
                          const GridShape& full_grid, const GridShape& half_grid, int passes,
                          std::span<uint8_t> scratch) noexcept;

}  // namespace drivable::pipeline
