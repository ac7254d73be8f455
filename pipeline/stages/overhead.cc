#include "pipeline/stages/overhead.h"

#include <algorithm>
#include <bit>
#include <limits>

#include "pipeline/stages/back_pixel_runs.h"

namespace drivable::pipeline {
namespace {

// floor[b] = the lowest of `block_min` over block b and its 8 neighbours (brows x bcols blocks).
void block_floor(std::span<const float> block_min, int brows, int bcols, std::span<float> floor) noexcept {
  const auto ucols = static_cast<std::size_t>(bcols);
  for (int br = 0; br < brows; ++br)
    for (int bc = 0; bc < bcols; ++bc) {
      float m = std::numeric_limits<float>::infinity();
      for (int rr = std::max(0, br - 1); rr <= std::min(brows - 1, br + 1); ++rr)
        for (int cc = std::max(0, bc - 1); cc <= std::min(bcols - 1, bc + 1); ++cc)
          m = std::min(m, block_min[static_cast<std::size_t>(rr) * ucols + static_cast<std::size_t>(cc)]);
      floor[static_cast<std::size_t>(br) * ucols + static_cast<std::size_t>(bc)] = m;
    }
}

// block_floor for the blocks of rows [br0, br1) and columns [bc0, bc1) only (the same values there; the rest of
// `floor` is left alone).
void block_floor_range(std::span<const float> block_min, int brows, int bcols, int br0, int br1, int bc0, int bc1,
                       std::span<float> floor) noexcept {
  const auto ucols = static_cast<std::size_t>(bcols);
  for (int br = br0; br < br1; ++br)
    for (int bc = bc0; bc < bc1; ++bc) {
      float m = std::numeric_limits<float>::infinity();
      for (int rr = std::max(0, br - 1); rr <= std::min(brows - 1, br + 1); ++rr)
        for (int cc = std::max(0, bc - 1); cc <= std::min(bcols - 1, bc + 1); ++cc)
          m = std::min(m, block_min[static_cast<std::size_t>(rr) * ucols + static_cast<std::size_t>(cc)]);
      floor[static_cast<std::size_t>(br) * ucols + static_cast<std::size_t>(bc)] = m;
    }
}

// Marks of drop_and_clip_overhead's `tall` scratch.
constexpr uint8_t kTallCell = 1;     // max - min above the clearance: the spread is clipped
constexpr uint8_t kDroppedCell = 2;  // dropped by the E9 test

}  // namespace

int drop_overhead_cells(const GridShape& grid, float clearance_m, const PointsView& points,
                        std::span<int32_t> pixel_cell, const CellStats& stats, std::span<float> block_min) noexcept {
  constexpr int kB = kOverheadBlockCells;
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const int brows = (grid.rows + kB - 1) / kB, bcols = (grid.cols + kB - 1) / kB;
  const auto nblocks = static_cast<std::size_t>(brows) * static_cast<std::size_t>(bcols);
  const auto cols = static_cast<std::size_t>(grid.cols);
  const auto block_of = [&](std::size_t cell) {  // one division: the rest are shifts (kB is a power of two)
    const std::size_t r = cell / cols;
    return (r / kB) * static_cast<std::size_t>(bcols) + (cell - r * cols) / kB;
  };
  // Per pixel, not per cell: a scan touches a few percent of the 375 000 cells.
  std::fill(block_min.begin(), block_min.begin() + static_cast<std::ptrdiff_t>(nblocks), kInf);
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (pixel_cell[i] < 0) continue;
    float& m = block_min[block_of(static_cast<std::size_t>(pixel_cell[i]))];
    m = std::min(m, points.z[i]);
  }
  const std::span<float> floor = block_min.subspan(nblocks, nblocks);
  block_floor(block_min.first(nblocks), brows, bcols, floor);
  // Once a cell is dropped its min_z is +inf, so its later pixels meet the test too: one pass decides per cell.
  int dropped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (pixel_cell[i] < 0) continue;
    const auto cell = static_cast<std::size_t>(pixel_cell[i]);
    if (!(stats.min_z[cell] - floor[block_of(cell)] > clearance_m)) continue;
    if (stats.points[cell] != 0) ++dropped;
    stats.min_z[cell] = kInf;
    stats.max_z[cell] = -kInf;
    stats.points[cell] = 0;
    pixel_cell[i] = -1;
  }
  return dropped;
}

OverheadResult drop_and_clip_overhead(const GridShape& grid, const CellBox& box, float clearance_m,
                                      const PointsView& points, std::span<int32_t> pixel_cell, const CellStats& stats,
                                      std::span<float> block_min, std::span<uint8_t> tall) noexcept {
  constexpr int kB = kOverheadBlockCells;
  constexpr int kShift = std::countr_zero(static_cast<unsigned>(kB));
  constexpr float kInf = std::numeric_limits<float>::infinity();
  OverheadResult result;
  const int brows = (grid.rows + kB - 1) / kB, bcols = (grid.cols + kB - 1) / kB;
  const auto nblocks = static_cast<std::size_t>(brows) * static_cast<std::size_t>(bcols);
  std::fill(block_min.begin(), block_min.begin() + static_cast<std::ptrdiff_t>(nblocks), kInf);
  if (box.empty()) return result;
  // The lowest point of a block is the lowest cell minimum in it (empty cells hold +inf).
  for (int r = box.row0; r < box.row1; ++r) {
    const float* min_z = stats.min_z.data() + grid.index(r, 0);
    float* blocks = block_min.data() + static_cast<std::size_t>(r >> kShift) * static_cast<std::size_t>(bcols);
    for (int c = box.col0; c < box.col1; ++c) {
      float& m = blocks[c >> kShift];
      m = std::min(m, min_z[c]);
    }
  }
  const std::span<float> floor = block_min.subspan(nblocks, nblocks);
  // Only the blocks of the box are read below; outside it every block minimum is +inf.
  block_floor_range(block_min.first(nblocks), brows, bcols, box.row0 >> kShift, ((box.row1 - 1) >> kShift) + 1,
                    box.col0 >> kShift, ((box.col1 - 1) >> kShift) + 1, floor);
  // Per cell: dropped (drop_overhead_cells' test), else tall (some point may be above min + clearance). The marked
  // cells lie in [lo, hi] (flat indices), which the pass over the points tests first.
  int lo = std::numeric_limits<int>::max(), hi = -1;
  for (int r = box.row0; r < box.row1; ++r) {
    const float* floors = floor.data() + static_cast<std::size_t>(r >> kShift) * static_cast<std::size_t>(bcols);
    for (int c = box.col0; c < box.col1; ++c) {
      const auto cell = static_cast<std::size_t>(grid.index(r, c));
      if (stats.points[cell] == 0) continue;
      if (stats.min_z[cell] - floors[c >> kShift] > clearance_m) {
        ++result.dropped_cells;
        stats.min_z[cell] = kInf;
        stats.max_z[cell] = -kInf;
        stats.points[cell] = 0;
        tall[cell] = kDroppedCell;
      } else if (stats.max_z[cell] - stats.min_z[cell] > clearance_m) {
        tall[cell] = kTallCell;
        stats.max_z[cell] = stats.min_z[cell];
      } else {
        continue;
      }
      lo = std::min(lo, static_cast<int>(cell)), hi = std::max(hi, static_cast<int>(cell));
    }
  }
  if (hi < 0) return result;
  // Every point's cell had points: the points of a dropped cell leave the map, those of a tall cell set its max.
  const auto span = static_cast<uint32_t>(hi - lo);
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n;) {
    // Runs without a cell are skipped sixteen pixels at a time. A dropped cell's pixel becomes -1 after its test.
    for (i = next_mapped_pixel(pixel_cell.data(), i, n); i < n && pixel_cell[i] >= 0; ++i) {
      const int32_t cell = pixel_cell[i];
      const auto c = static_cast<std::size_t>(cell);
      if (static_cast<uint32_t>(cell - lo) > span || tall[c] == 0) continue;
      if (tall[c] == kDroppedCell) {
        pixel_cell[i] = -1;
        continue;
      }
      const float z = points.z[i];
      if (z - stats.min_z[c] > clearance_m) {
        ++result.overhead_points;
        continue;
      }
      stats.max_z[c] = std::max(stats.max_z[c], z);
    }
  }
  fill_box_except(tall, grid, box, CellBox{}, uint8_t{0});
  return result;
}

int clip_overhead_spread(const PointsView& points, std::span<const int32_t> pixel_cell, float clearance_m,
                         const CellStats& stats) noexcept {
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    stats.max_z[c] = stats.min_z[c];
  }
  int overhead = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    const float z = points.z[i];
    if (z - stats.min_z[c] > clearance_m) {
      ++overhead;
      continue;
    }
    stats.max_z[c] = std::max(stats.max_z[c], z);
  }
  return overhead;
}

int discount_overhead_obstacles(const PointsView& points, std::span<const int32_t> pixel_cell,
                                std::span<const float> g, const GroundModelParams& model, float clearance_m,
                                std::span<const uint8_t> point_label,
                                std::span<uint16_t> cell_obstacle_points) noexcept {
  int taken = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (point_label[i] != static_cast<uint8_t>(PointLabel::kObstacle) || pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    if (!(g[c] > 0.0f) || points.z[i] - height_from_g(g[c], model.height_limit_m) <= clearance_m) continue;
    if (cell_obstacle_points[c] > 0) --cell_obstacle_points[c];
    ++taken;
  }
  return taken;
}

}  // namespace drivable::pipeline
