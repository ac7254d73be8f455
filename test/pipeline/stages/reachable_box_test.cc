// The box passes of the reachable area (reachable_box.h) against the whole-grid passes of reachable_area.h on
// random inputs that keep to each box pass's contract: the same cells inside the box, and the whole-grid result
// empty outside it. The stage itself against the whole-grid passes on frames with stale buffers.
#include "pipeline/stages/reachable_box.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "config/config.h"
#include "pipeline/stages/perception.h"
#include "pipeline/stages/reachable_area.h"

namespace drivable::pipeline {
namespace {

std::size_t at(const GridShape& g, int r, int c) { return static_cast<std::size_t>(g.index(r, c)); }

bool inside(const CellBox& b, int r, int c) { return r >= b.row0 && r < b.row1 && c >= b.col0 && c < b.col1; }

// Cells of `v` set outside `box`.
int set_outside(const std::vector<uint8_t>& v, const GridShape& g, const CellBox& box) {
  int n = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) n += (!inside(box, r, c) && v[at(g, r, c)]) ? 1 : 0;
  return n;
}

// Cells of `box` where a and b differ.
int differ_inside(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b, const GridShape& g,
                  const CellBox& box) {
  int n = 0;
  for (int r = box.row0; r < box.row1; ++r)
    for (int c = box.col0; c < box.col1; ++c) n += a[at(g, r, c)] != b[at(g, r, c)] ? 1 : 0;
  return n;
}

CellBox random_box(std::mt19937& rng, const GridShape& g) {
  std::uniform_int_distribution<int> rr(0, g.rows - 1), cc(0, g.cols - 1);
  int r0 = rr(rng), r1 = rr(rng), c0 = cc(rng), c1 = cc(rng);
  if (r0 > r1) std::swap(r0, r1);
  if (c0 > c1) std::swap(c0, c1);
  return CellBox{r0, r1 + 1, c0, c1 + 1};
}

// Each cell of `box` set with probability p; the rest of `v` 0.
void scatter(std::mt19937& rng, const GridShape& g, const CellBox& box, double p, std::vector<uint8_t>& v) {
  std::fill(v.begin(), v.end(), uint8_t{0});
  std::bernoulli_distribution on(p);
  for (int r = box.row0; r < box.row1; ++r)
    for (int c = box.col0; c < box.col1; ++c) v[at(g, r, c)] = on(rng) ? 1 : 0;
}

// A box buffer's cells outside the box are whatever an earlier scan left: fill them with noise.
void stale(std::mt19937& rng, std::vector<uint8_t>& v) {
  std::bernoulli_distribution on(0.5);
  for (auto& x : v) x = on(rng) ? 1 : 0;
}

TEST(ReachableBox, LineMaskBoxIsTheLineMaskAndNothingLiesBeyondTheMargin) {
  // The stage's half grid and bins, and a small grid with coarse bins (wide spans, a large margin per cell).
  for (const auto& [grid, bins] : {std::pair{GridShape{375, 250, 0.4f, 125, 125}, 1440},
                                   std::pair{GridShape{40, 30, 0.4f, 10, 20}, 90}}) {
    PolarLut lut;
    lut.build(grid, bins);
    const int margin = line_mask_margin(grid, lut);
    std::vector<uint8_t> ground(grid.cells()), whole(grid.cells()), boxed(grid.cells());
    std::vector<float> boundary(static_cast<std::size_t>(bins)), table(line_mask_table_size(bins));
    std::mt19937 rng(7);
    int nonempty = 0, beyond = 0;
    for (int trial = 0; trial < 40; ++trial) {
      // Ground in a random box (sometimes a single cell, sometimes sparse), as a scan's street or one far return.
      CellBox g = random_box(rng, grid);
      if (trial % 4 == 0) g = CellBox{g.row0, g.row0 + 1, g.col0, g.col0 + 1};
      scatter(rng, grid, g, trial % 3 == 0 ? 0.02 : 0.6, ground);
      line_mask(ground, lut, boundary, whole);
      const CellBox vehicle{grid.vehicle_row, grid.vehicle_row + 1, grid.vehicle_col, grid.vehicle_col + 1};
      const CellBox box = box_union(g, vehicle).grown(margin, grid);
      stale(rng, boxed);
      line_mask_box(ground, lut, grid, box, table, boxed);
      EXPECT_EQ(differ_inside(whole, boxed, grid, box), 0) << trial;
      EXPECT_EQ(set_outside(whole, grid, box), 0) << trial;
      nonempty += std::count(whole.begin(), whole.end(), uint8_t{1}) > 0 ? 1 : 0;
      beyond += set_outside(whole, grid, box_union(g, vehicle)) > 0 ? 1 : 0;
    }
    EXPECT_GT(nonempty, 20);
    EXPECT_GT(beyond, 5);  // the spans do reach past the ground's box: the margin is needed
  }
}

TEST(ReachableBox, CloseMaskBoxIsTheClosingInsideTheBox) {
  const GridShape grid{60, 45, 0.4f, 10, 20};
  std::vector<uint8_t> whole(grid.cells()), boxed(grid.cells()), scratch(close_mask_box_scratch(grid));
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    // The box at random (often at the grid's edges); the set cells one cell inside it (or at the grid's edge).
    CellBox box = random_box(rng, grid);
    if (trial % 5 == 0) box = CellBox::whole(grid);
    const CellBox set{box.row0 > 0 ? box.row0 + 1 : 0, box.row1 < grid.rows ? box.row1 - 1 : grid.rows,
                      box.col0 > 0 ? box.col0 + 1 : 0, box.col1 < grid.cols ? box.col1 - 1 : grid.cols};
    if (set.empty()) continue;
    scatter(rng, grid, set, 0.7, whole);
    stale(rng, boxed);
    for (int r = box.row0; r < box.row1; ++r)
      for (int c = box.col0; c < box.col1; ++c) boxed[at(grid, r, c)] = whole[at(grid, r, c)];
    close_mask(whole, grid.rows, grid.cols, scratch);
    close_mask_box(boxed, grid, box, scratch);
    EXPECT_EQ(differ_inside(whole, boxed, grid, box), 0) << trial;
    EXPECT_EQ(set_outside(whole, grid, box), 0) << trial;
  }
}

TEST(ReachableBox, CloseObstaclesBoxFindsTheSameClustersAndLines) {
  const GridShape grid{70, 50, 0.4f, 10, 20};
  std::vector<uint8_t> obstacle(grid.cells()), closed_whole(grid.cells()), closed_box(grid.cells()),
      visited(grid.cells());
  std::vector<int32_t> queue(grid.cells());
  std::mt19937 rng(13);
  for (const float radius : {4.0f, 2.5f, 9.0f}) {
    auto offsets = disc_offsets(radius);
    for (int trial = 0; trial < 60; ++trial) {
      // Every third trial the offsets in another order: not rows of a disc, the one-by-one path.
      auto order = offsets;
      if (trial % 3 == 2) std::shuffle(order.begin(), order.end(), rng);
      const CellBox box = trial % 7 == 0 ? CellBox::whole(grid) : random_box(rng, grid);
      scatter(rng, grid, box, trial % 2 == 0 ? 0.05 : 0.3, obstacle);
      const int whole_clusters = close_obstacles(obstacle, grid, order, visited, queue, closed_whole);
      stale(rng, closed_box);
      stale(rng, visited);
      const int box_clusters = close_obstacles_box(obstacle, grid, box, order, visited, queue, closed_box);
      EXPECT_EQ(box_clusters, whole_clusters) << radius << " " << trial;
      EXPECT_EQ(differ_inside(closed_whole, closed_box, grid, box), 0) << radius << " " << trial;
      EXPECT_EQ(set_outside(closed_whole, grid, box), 0) << radius << " " << trial;
    }
  }
}

TEST(ReachableBox, ForwardFloodFillBoxReachesTheSameCells) {
  const GridShape grid{60, 40, 0.4f, 15, 18};
  std::vector<uint8_t> mask(grid.cells()), closed(grid.cells()), whole(grid.cells()), boxed(grid.cells());
  std::vector<int32_t> queue(grid.cells());
  std::mt19937 rng(17);
  int filled = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const CellBox vehicle{grid.vehicle_row, grid.vehicle_row + 1, grid.vehicle_col, grid.vehicle_col + 1};
    const CellBox set = box_union(random_box(rng, grid), vehicle);
    scatter(rng, grid, set, 0.9, mask);
    std::bernoulli_distribution wall(0.08);
    for (auto& c : closed) c = wall(rng) ? 1 : 0;
    const CellBox box = trial % 2 == 0 ? set : set.grown(3, grid);
    const int n_whole = forward_flood_fill(mask, closed, grid, queue, whole);
    stale(rng, boxed);
    const int n_box = forward_flood_fill_box(mask, closed, grid, box, queue, boxed);
    EXPECT_EQ(n_box, n_whole) << trial;
    EXPECT_EQ(differ_inside(whole, boxed, grid, box), 0) << trial;
    EXPECT_EQ(set_outside(whole, grid, box), 0) << trial;
    filled += n_whole > 20 ? 1 : 0;
  }
  EXPECT_GT(filled, 20);
}

TEST(ReachableBox, DownAndUpsamplingInABoxMatchTheWholeGridOnOddGrids) {
  for (const GridShape full : {GridShape{31, 23, 0.2f, 10, 11}, GridShape{30, 24, 0.2f, 10, 12}}) {
    const GridShape half = full.half();
    std::vector<uint8_t> f(full.cells()), h_whole(half.cells()), h_box(half.cells()), up_whole(full.cells()),
        up_box(full.cells());
    std::mt19937 rng(19);
    for (int trial = 0; trial < 50; ++trial) {
      const CellBox hb = random_box(rng, half);
      const CellBox fb = full_box(hb, full);
      scatter(rng, full, fb, 0.2, f);
      downsample_any(f, full, h_whole, half);
      stale(rng, h_box);
      downsample_any_box(f, full, h_box, half, hb);
      EXPECT_EQ(differ_inside(h_whole, h_box, half, hb), 0) << trial;
      EXPECT_EQ(set_outside(h_whole, half, hb), 0) << trial;
      upsample(h_whole, half, up_whole, full);
      stale(rng, up_box);
      for (int r = 0; r < half.rows; ++r)  // outside the box the half grid is stale: it must not be read
        for (int c = 0; c < half.cols; ++c)
          if (!inside(hb, r, c)) h_box[at(half, r, c)] = 1;
      upsample_box(h_box, half, hb, up_box, full);
      EXPECT_EQ(up_box, up_whole) << trial;
    }
  }
}

// E16 from its contract, one cell at a time: a cell joins when a 4-neighbour was reachable before the pass, it is in
// the mask, not blocked, and its half cell is not a closing line.
void grow_reference(std::vector<uint8_t>& reach, const std::vector<uint8_t>& mask, const std::vector<uint8_t>& blocked,
                    const std::vector<uint8_t>& closed, const std::vector<uint8_t>& obstacle, const GridShape& full,
                    const GridShape& half, int passes) {
  for (int pass = 0; pass < passes; ++pass) {
    const std::vector<uint8_t> before = reach;
    for (int r = 0; r < full.rows; ++r) {
      for (int c = 0; c < full.cols; ++c) {
        const std::size_t i = at(full, r, c), h = at(half, r / 2, c / 2);
        bool next = false;
        for (const auto& [dr, dc] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}})
          next = next || (full.contains(r + dr, c + dc) && before[at(full, r + dr, c + dc)]);
        if (next && mask[i] && !blocked[i] && !(closed[h] && !obstacle[h])) reach[i] = 1;
      }
    }
  }
}

TEST(ReachableBox, GrowReachableEdgesBoxIsE16InsideTheBox) {
  const GridShape full{41, 36, 0.2f, 10, 12};
  const GridShape half = full.half();
  std::vector<uint8_t> reach(full.cells()), mask(full.cells()), blocked(full.cells()), closed(half.cells()),
      obstacle(half.cells()), scratch(grow_edges_scratch(full));
  std::mt19937 rng(23);
  int grown = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const CellBox box = trial % 6 == 0 ? CellBox::whole(full) : random_box(rng, full);
    scatter(rng, full, box, 0.85, mask);
    scatter(rng, full, box, 0.15, reach);
    for (std::size_t i = 0; i < reach.size(); ++i) reach[i] &= mask[i];
    std::bernoulli_distribution on(0.1);
    for (auto& b : blocked) b = on(rng) ? 1 : 0;
    for (auto& c : closed) c = on(rng) ? 1 : 0;
    for (auto& o : obstacle) o = on(rng) ? 1 : 0;
    std::vector<uint8_t> expected = reach;
    grow_reference(expected, mask, blocked, closed, obstacle, full, half, 2);
    const auto before = std::count(reach.begin(), reach.end(), uint8_t{1});
    grow_reachable_edges_box(reach, mask, blocked, closed, obstacle, full, half, box, 2, scratch);
    EXPECT_EQ(reach, expected) << trial;
    grown += std::count(reach.begin(), reach.end(), uint8_t{1}) > before ? 1 : 0;
  }
  EXPECT_GT(grown, 40);
}

// The whole-grid passes as the stage ran them before the boxes (session 4), for the stage test below.
void reachable_whole_grid(const PerceptionBuffers& b, const config::Config& config, std::vector<uint8_t>& reach_mask,
                          std::vector<uint8_t>& reachable) {
  const GridShape grid = GridShape::from(config.grid), half = grid.half();
  PolarLut lut;
  lut.build(half, ReachableStage::kAzimuthBins);
  std::vector<float> boundary(static_cast<std::size_t>(ReachableStage::kAzimuthBins));
  std::vector<uint8_t> ground(half.cells()), obstacle(half.cells()), mask(half.cells()), closed(half.cells()),
      reach(half.cells()), visited(half.cells()), scratch(half.cells()), blocked(grid.cells()),
      edge(grow_edges_scratch(grid));
  std::vector<int32_t> queue(half.cells());
  reach_mask.assign(grid.cells(), 0);
  reachable.assign(grid.cells(), 0);
  for (std::size_t c = 0; c < grid.cells(); ++c) {
    reach_mask[c] = b.cell_state[c] == static_cast<uint8_t>(CellState::kGround) ? 1 : 0;
    blocked[c] = (b.obstacle_cell[c] | b.step_cell[c]) ? 1 : 0;
  }
  downsample_any(reach_mask, grid, ground, half);
  line_mask(ground, lut, boundary, mask);
  close_mask(mask, half.rows, half.cols, scratch);
  downsample_any(blocked, grid, obstacle, half);
  const float radius = std::min(ReachableStage::kMaxClosingCells,
                                static_cast<float>(config.perception.obstacle_closing_m) / half.cell_m);
  close_obstacles(obstacle, half, disc_offsets(radius), visited, queue, closed);
  forward_flood_fill(mask, closed, half, queue, reach);
  upsample(reach, half, reachable, grid);
  upsample(mask, half, reach_mask, grid);
  grow_reachable_edges(reachable, reach_mask, blocked, closed, obstacle, grid, half, ReachableStage::kEdgePasses, edge);
}

TEST(ReachableBox, StageMatchesTheWholeGridPassesOnFramesWithStaleBuffers) {
  // Two frames used in turn, as a frame pool does: each scan's cells in another box of the grid, so that the
  // stage's own buffers hold the other scan's cells outside the box.
  const config::Config config;
  const GridShape grid = GridShape::from(config.grid);
  ReachableStage stage(config);
  std::vector<Frame> frames(2);
  for (auto& f : frames) f.allocate(config, 4, 8, 1);
  std::mt19937 rng(29);
  int reached = 0;
  for (int scan = 0; scan < 6; ++scan) {
    PerceptionBuffers& b = frames[static_cast<std::size_t>(scan % 2)].perception;
    // A street along x through the vehicle, narrow or wide; obstacles and steps along its sides.
    std::uniform_int_distribution<int> half_width(8, 90), len(50, grid.rows);
    const int w = half_width(rng);
    const CellBox street{std::max(0, grid.vehicle_row - len(rng) / 3), std::min(grid.rows, grid.vehicle_row + len(rng)),
                         grid.vehicle_col - w, grid.vehicle_col + w};
    std::fill(b.cell_state.begin(), b.cell_state.end(), uint8_t{0});
    std::fill(b.obstacle_cell.begin(), b.obstacle_cell.end(), uint8_t{0});
    std::fill(b.step_cell.begin(), b.step_cell.end(), uint8_t{0});
    std::bernoulli_distribution hit(0.3), obstacle(0.02), side(0.5);
    for (int r = street.row0; r < street.row1; ++r) {
      for (int c = street.col0; c < street.col1; ++c) {
        const std::size_t i = at(grid, r, c);
        const bool edge = c < street.col0 + 3 || c >= street.col1 - 3;
        if (edge) {
          (side(rng) ? b.obstacle_cell[i] : b.step_cell[i]) = hit(rng) ? 1 : 0;
          b.cell_state[i] = static_cast<uint8_t>(CellState::kObstacle);
        } else if (hit(rng)) {
          b.cell_state[i] = static_cast<uint8_t>(CellState::kGround);
          b.obstacle_cell[i] = obstacle(rng) ? 1 : 0;
        }
      }
    }
    // Boxes as the elevation and ground stages leave them (every third scan unknown: the whole grid).
    b.cell_box = b.count_box = b.ground_box = street;
    b.cell_box_known = b.count_box_known = b.ground_box_known = scan % 3 != 2;
    Frame& frame = frames[static_cast<std::size_t>(scan % 2)];
    stage.process(frame);
    std::vector<uint8_t> reach_mask, reachable;
    reachable_whole_grid(b, config, reach_mask, reachable);
    EXPECT_EQ(b.reach_mask, reach_mask) << scan;
    EXPECT_EQ(b.reachable, reachable) << scan;
    reached += std::count(reachable.begin(), reachable.end(), uint8_t{1}) > 1000 ? 1 : 0;
  }
  EXPECT_GT(reached, 3);
}

}  // namespace
}  // namespace drivable::pipeline
