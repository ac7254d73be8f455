// The passes restricted to a box of cells (CellBox, perception_buffers.h) against their whole-grid versions: on
// grids that are 0 / empty outside a box (at the grid's edges too, and empty boxes), the box pass must give the
// whole-grid result inside the box and leave every other cell as it was. Also the per-cell E9 / clip pass against
// drop_overhead_cells + clip_overhead_spread on random scans with overhead and tall cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/grid_output.h"
#include "pipeline/stages/ground_refine.h"
#include "pipeline/stages/overhead.h"

namespace drivable::pipeline {
namespace {

constexpr float kUntouched = -7.0f;  // a value no pass writes

bool in_box(const CellBox& b, int r, int c) { return !b.empty() && r >= b.row0 && r < b.row1 && c >= b.col0 && c < b.col1; }

// Grey levels (with ties and unknown cells) inside `box`, 0 outside.
std::vector<float> grid_in_box(const GridShape& g, const CellBox& box, unsigned seed, float unknown_share) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> level(0, 6);
  std::vector<float> v(g.cells(), 0.0f);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (in_box(box, r, c) && u(rng) >= unknown_share)
        v[static_cast<std::size_t>(g.index(r, c))] = 120.0f + 1.5f * static_cast<float>(level(rng)) + (u(rng) < 0.3f ? u(rng) : 0.0f);
  return v;
}

// Boxes inside, at the edges and across the whole of a 37 x 53 grid, and an empty one.
const GridShape kGrid{37, 53, 0.2f, 10, 26};
const std::array<CellBox, 6> kBoxes{{{5, 20, 9, 30}, {0, 12, 0, 8}, {30, 37, 45, 53}, {0, 37, 0, 53}, {3, 4, 50, 53}, {}}};

TEST(CellBoxPasses, BoxOfCellsIsTheirBoundingBox) {
  const GridShape g{9, 11, 0.2f, 0, 0};
  EXPECT_TRUE(box_of_cells({}, g).empty());
  const std::vector<int32_t> cells{g.index(4, 7), g.index(2, 9), g.index(6, 1), g.index(5, 5)};
  const CellBox b = box_of_cells(cells, g);
  EXPECT_EQ(b.row0, 2);
  EXPECT_EQ(b.row1, 7);
  EXPECT_EQ(b.col0, 1);
  EXPECT_EQ(b.col1, 10);
}

TEST(CellBoxPasses, FillBoxExceptFillsOnlyTheBoxOutsideKeep) {
  std::vector<int> v(kGrid.cells(), 0);
  const CellBox box{2, 20, 3, 40}, keep{10, 30, 10, 20};
  fill_box_except(std::span<int>(v), kGrid, box, keep, 5);
  for (int r = 0; r < kGrid.rows; ++r)
    for (int c = 0; c < kGrid.cols; ++c)
      ASSERT_EQ(v[static_cast<std::size_t>(kGrid.index(r, c))], in_box(box, r, c) && !in_box(keep, r, c) ? 5 : 0) << r << "," << c;
}

TEST(CellBoxPasses, GroundPassesOnTheBoxEqualTheWholeGrid) {
  const GroundModelParams params;
  unsigned seed = 1;
  for (const CellBox& box : kBoxes) {
    for (float unknown : {0.2f, 0.8f}) {
      const std::vector<float> src = grid_in_box(kGrid, box, ++seed, unknown);
      // Dilation.
      std::vector<float> full(src.size()), scratch(src.size());
      dilate_unknown(src, kGrid.rows, kGrid.cols, scratch, full);
      std::vector<float> part(src.size(), kUntouched), ring(5 * static_cast<std::size_t>(kGrid.cols));
      const CellBox grown = dilate_unknown_box(src, kGrid, box, ring, part);
      for (int r = 0; r < kGrid.rows; ++r)
        for (int c = 0; c < kGrid.cols; ++c) {
          const auto i = static_cast<std::size_t>(kGrid.index(r, c));
          ASSERT_EQ(part[i], in_box(grown, r, c) ? full[i] : kUntouched) << r << "," << c;
          if (!in_box(grown, r, c)) {
            ASSERT_EQ(full[i], 0.0f) << r << "," << c;
          }
        }
      // Extremum filter on the dilated grid (0 outside `grown`).
      std::vector<float> filtered(src.size());
      extremum_filter(full, kGrid.rows, kGrid.cols, 3, 7, filtered);
      std::vector<float> filtered_part(src.size(), kUntouched);
      extremum_filter_box(full, kGrid, grown, 3, 7, filtered_part);
      for (int r = 0; r < kGrid.rows; ++r)
        for (int c = 0; c < kGrid.cols; ++c) {
          const auto i = static_cast<std::size_t>(kGrid.index(r, c));
          ASSERT_EQ(filtered_part[i], in_box(grown, r, c) ? filtered[i] : kUntouched) << r << "," << c;
          if (!in_box(grown, r, c)) {
            ASSERT_EQ(filtered[i], 0.0f);
          }
        }
      // Steps.
      std::vector<uint8_t> steps(src.size(), 9), steps_part(src.size(), 9);
      const int marked = mark_steps(filtered, kGrid.rows, kGrid.cols, params, steps);
      EXPECT_EQ(mark_steps_box(filtered, kGrid, grown, params, steps_part), marked);
      for (int r = 0; r < kGrid.rows; ++r)
        for (int c = 0; c < kGrid.cols; ++c) {
          const auto i = static_cast<std::size_t>(kGrid.index(r, c));
          ASSERT_EQ(steps_part[i], in_box(grown, r, c) ? steps[i] : 9) << r << "," << c;
          if (!in_box(grown, r, c)) {
            ASSERT_EQ(steps[i], 0);
          }
        }
    }
  }
}

// Random points over part of the grid: road near z = 0, some tall cells (walls) and an overhead deck.
struct Scan {
  std::vector<float> x, y, z, range;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, range}; }
};

Scan random_scan(const GridShape& g, unsigned seed, int points) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Scan s;
  for (int k = 0; k < points; ++k) {
    // x, y over a band of the grid (and a little outside it); no return now and then.
    const float x = (u(rng) * 0.8f - 0.2f) * static_cast<float>(g.rows) * g.cell_m;
    const float y = (u(rng) * 0.5f - 0.3f) * static_cast<float>(g.cols) * g.cell_m;
    float z = 0.05f * u(rng);
    if (u(rng) < 0.15f) z = 3.0f * u(rng);           // a wall / a car
    if (x > 3.0f && x < 4.2f) z = 3.1f + 0.05f * u(rng);  // a gantry deck over the road
    s.x.push_back(x);
    s.y.push_back(y);
    s.z.push_back(z);
    s.range.push_back(u(rng) < 0.05f ? 0.0f : 10.0f);
  }
  return s;
}

TEST(CellBoxPasses, ElevationOnTheBoxEqualsTheWholeGrid) {
  const GridShape g{60, 50, 0.2f, 15, 25};
  const std::size_t cells = g.cells();
  // The buffers as the previous scan left them: cells of an earlier scan, empty outside its box.
  const Scan before = random_scan(g, 3, 900);
  std::vector<float> mn(cells), mx(cells);
  std::vector<uint16_t> count(cells);
  std::vector<int32_t> pixel_cell(before.x.size());
  std::vector<uint8_t> state(cells, 0);
  const CellStats stats{mn, mx, count};
  project_points(before.view(), g, pixel_cell, stats);
  CellBox previous;
  {
    std::vector<int32_t> hit;
    for (int32_t c : pixel_cell)
      if (c >= 0) hit.push_back(c);
    previous = box_of_cells(hit, g);
  }
  classify_cells(stats, 0.15f, state);
  for (unsigned seed : {4u, 5u, 6u}) {
    const Scan scan = random_scan(g, seed, 1200 + static_cast<int>(seed));
    // Whole grid.
    std::vector<float> mn_full(cells), mx_full(cells);
    std::vector<uint16_t> count_full(cells);
    std::vector<int32_t> cell_full(scan.x.size());
    std::vector<uint8_t> state_full(cells);
    const CellStats full{mn_full, mx_full, count_full};
    const int inside = project_points(scan.view(), g, cell_full, full);
    // Boxes, on the buffers of the previous scan.
    std::vector<int32_t> cell_box(scan.x.size());
    CellBox occupied;
    EXPECT_EQ(project_points_box(scan.view(), g, cell_box, stats, previous, occupied), inside);
    EXPECT_EQ(cell_box, cell_full);
    std::vector<int32_t> hit;
    for (int32_t c : cell_full)
      if (c >= 0) hit.push_back(c);
    const CellBox expected = box_of_cells(hit, g);
    EXPECT_EQ(occupied.row0, expected.row0);
    EXPECT_EQ(occupied.row1, expected.row1);
    EXPECT_EQ(occupied.col0, expected.col0);
    EXPECT_EQ(occupied.col1, expected.col1);
    EXPECT_EQ(mn, mn_full);
    EXPECT_EQ(mx, mx_full);
    EXPECT_EQ(count, count_full);
    classify_cells(full, 0.15f, state_full);
    classify_cells_box(stats, 0.15f, g, occupied, previous, state);
    EXPECT_EQ(state, state_full);
    previous = occupied;
  }
}

TEST(CellBoxPasses, DropAndClipPerCellEqualsTheTwoPointPasses) {
  const GridShape g{64, 48, 0.2f, 16, 24};
  int dropped_total = 0, overhead_total = 0;
  for (unsigned seed : {11u, 12u, 13u, 14u}) {
    for (float clearance : {2.5f, 1.0f}) {
      const Scan scan = random_scan(g, seed, 3000);
      std::vector<float> mn(g.cells()), mx(g.cells());
      std::vector<uint16_t> count(g.cells());
      std::vector<int32_t> cell(scan.x.size());
      CellBox occupied;
      project_points_box(scan.view(), g, cell, CellStats{mn, mx, count}, CellBox::whole(g), occupied);
      // The two point passes on a copy.
      std::vector<float> mn2 = mn, mx2 = mx;
      std::vector<uint16_t> count2 = count;
      std::vector<int32_t> cell2 = cell;
      std::vector<float> scratch(2 * overhead_blocks(g)), scratch2(scratch.size());
      const int dropped = drop_overhead_cells(g, clearance, scan.view(), cell2, CellStats{mn2, mx2, count2}, scratch2);
      const int overhead = clip_overhead_spread(scan.view(), cell2, clearance, CellStats{mn2, mx2, count2});
      std::vector<uint8_t> tall(g.cells(), 0);
      const OverheadResult r =
          drop_and_clip_overhead(g, occupied, clearance, scan.view(), cell, CellStats{mn, mx, count}, scratch, tall);
      EXPECT_EQ(r.dropped_cells, dropped);
      EXPECT_EQ(r.overhead_points, overhead);
      EXPECT_EQ(cell, cell2);
      EXPECT_EQ(mn, mn2);
      EXPECT_EQ(mx, mx2);
      EXPECT_EQ(count, count2);
      EXPECT_TRUE(std::all_of(tall.begin(), tall.end(), [](uint8_t t) { return t == 0; }));
      dropped_total += dropped;
      overhead_total += overhead;
    }
  }
  // The scans exercise both parts.
  EXPECT_GT(dropped_total, 0);
  EXPECT_GT(overhead_total, 0);
}

TEST(CellBoxPasses, LabellingOnClearedCountsEqualsTheFillingVersion) {
  const GridShape g{40, 40, 0.2f, 10, 20};
  const Scan scan = random_scan(g, 21, 2000);
  std::vector<float> mn(g.cells()), mx(g.cells());
  std::vector<uint16_t> count(g.cells());
  std::vector<int32_t> cell(scan.x.size());
  const CellStats stats{mn, mx, count};
  project_points(scan.view(), g, cell, stats);
  std::vector<uint8_t> state(g.cells());
  classify_cells(stats, 0.15f, state);
  const GroundModelParams model;
  const GroundRefineParams refine;
  std::vector<float> gm(g.cells(), 0.0f);
  for (std::size_t c = 0; c < g.cells(); ++c)
    if (count[c] > 0) gm[c] = g_from_height(mn[c] + 0.01f, model.height_limit_m);
  std::vector<uint8_t> labels(cell.size()), labels2(cell.size());
  std::vector<uint16_t> gp(g.cells(), 3), op(g.cells(), 3), gp2(g.cells(), 0), op2(g.cells(), 0);
  std::vector<FloorEntry> cache(g.cells()), cache2(g.cells());
  const int ground = label_and_refine_points(scan.view(), cell, gm, g.rows, g.cols, state, mn, mx, model, refine, labels,
                                             gp, op, cache, 1);
  EXPECT_EQ(label_and_refine_points_cleared(scan.view(), cell, gm, g.rows, g.cols, state, mn, mx, model, refine,
                                            labels2, gp2, op2, cache2, 1),
            ground);
  EXPECT_GT(ground, 0);
  EXPECT_EQ(labels, labels2);
  EXPECT_EQ(gp, gp2);
  EXPECT_EQ(op, op2);
}

TEST(CellBoxPasses, OutputHeightsOnTheGroundBoxEqualTheWholeGrid) {
  config::Config config;
  config.grid.rows = 37, config.grid.cols = 53, config.grid.cell_m = 0.2, config.grid.vehicle_row = 10,
  config.grid.vehicle_col = 26;
  PerceptionBuffers b;
  b.allocate(config, 4, 8, 1);
  OutputGrid full, part;
  full.allocate(config.grid);
  part.allocate(config.grid);
  CellBox previous = CellBox::whole(b.grid);
  unsigned seed = 40;
  for (const CellBox& box : kBoxes) {
    b.ground_g = grid_in_box(b.grid, box, ++seed, 0.3f);
    b.ground_box = box;
    b.ground_box_known = true;
    write_output_grid(b, 5.0f, full);
    previous = write_output_grid_box(b, 5.0f, previous, part);
    EXPECT_EQ(std::memcmp(full.height_m.data(), part.height_m.data(), full.height_m.size() * sizeof(float)), 0);
    EXPECT_EQ(full.cls, part.cls);
    EXPECT_EQ(full.confidence, part.confidence);
  }
}

}  // namespace
}  // namespace drivable::pipeline
