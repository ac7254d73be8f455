// label_refine_discount_cleared (ground_refine.h) reads a cell once per run of neighbouring pixels in that cell and
// adds its counts per run: on scans made of runs (as a range-map row meets the grid at short range), broken by pixels
// outside the map, it gives the labels and counts of label_and_refine_points_cleared followed by
// discount_overhead_obstacles, scan after scan, and the saturated counts of a crowded cell reached in many runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/ground_refine.h"
#include "pipeline/stages/overhead.h"
#include "test/support/cell_scene.h"

namespace drivable::pipeline {
namespace {

constexpr auto kGroundCell = static_cast<uint8_t>(CellState::kGround);
constexpr auto kObstacleCell = static_cast<uint8_t>(CellState::kObstacle);
constexpr float kClearance = 2.5f;

struct RunScene : test::CellScene {
  void add(int32_t cell, float height) {
    pixel_cell.push_back(cell);
    x.push_back(0.0f);
    y.push_back(0.0f);
    z.push_back(height);
    range.push_back(10.0f);
  }
  // Cell statistics and classes from the points; G on a random share of the cells.
  void finish(std::mt19937& rng, float height_limit_m) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    min_z.assign(cells(), std::numeric_limits<float>::infinity());
    max_z.assign(cells(), -std::numeric_limits<float>::infinity());
    for (std::size_t i = 0; i < pixel_cell.size(); ++i) {
      if (pixel_cell[i] < 0) continue;
      const auto c = static_cast<std::size_t>(pixel_cell[i]);
      min_z[c] = std::min(min_z[c], z[i]);
      max_z[c] = std::max(max_z[c], z[i]);
    }
    state.assign(cells(), 0);
    for (std::size_t c = 0; c < cells(); ++c) {
      if (min_z[c] <= max_z[c]) state[c] = max_z[c] - min_z[c] > 0.15f ? kObstacleCell : kGroundCell;
    }
    g.assign(cells(), 0.0f);
    for (float& v : g) v = u(rng) < 0.2f ? 0.0f : g_from_height(0.3f * u(rng) - 0.1f, height_limit_m);
  }
};

// Runs of 1 to 12 pixels per cell, neighbouring cells along a row, every run broken off now and then by pixels
// outside the map; heights of ground, raised ground, walls and overhead structure.
RunScene run_scene(int rows, int cols, int runs, unsigned seed, float height_limit_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> length(1, 12), start(0, rows * cols - 1);
  RunScene s;
  s.rows = rows;
  s.cols = cols;
  int32_t cell = start(rng);
  for (int k = 0; k < runs; ++k) {
    if (u(rng) < 0.15f) {
      for (int j = length(rng); j > 0; --j) s.add(-1, 0.0f);
    }
    cell = u(rng) < 0.1f ? start(rng) : (cell + 1) % (rows * cols);
    for (int j = length(rng); j > 0; --j) {
      const float r = u(rng);
      s.add(cell, r < 0.6f ? 0.2f * u(rng) - 0.1f : (r < 0.8f ? 0.5f * u(rng) : 5.0f * u(rng)));
    }
  }
  s.finish(rng, height_limit_m);
  return s;
}

struct Labels {
  int ground = 0;
  std::vector<uint8_t> label;
  std::vector<uint16_t> ground_points, obstacle_points;
  bool operator==(const Labels&) const = default;
};

Labels two_calls(const RunScene& s, std::vector<FloorEntry>& cache, uint32_t scan) {
  const GroundModelParams model;
  const GroundRefineParams refine;
  Labels r{0, std::vector<uint8_t>(s.pixel_cell.size(), 9), std::vector<uint16_t>(s.cells(), 0),
           std::vector<uint16_t>(s.cells(), 0)};
  r.ground = label_and_refine_points_cleared(s.view(), s.pixel_cell, s.g, s.rows, s.cols, s.state, s.min_z, s.max_z,
                                             model, refine, r.label, r.ground_points, r.obstacle_points, cache, scan);
  discount_overhead_obstacles(s.view(), s.pixel_cell, s.g, model, kClearance, r.label, r.obstacle_points);
  return r;
}

Labels fused(const RunScene& s, std::vector<FloorEntry>& cache, uint32_t scan) {
  const GroundModelParams model;
  const GroundRefineParams refine;
  Labels r{0, std::vector<uint8_t>(s.pixel_cell.size(), 9), std::vector<uint16_t>(s.cells(), 0),
           std::vector<uint16_t>(s.cells(), 0)};
  r.ground = label_refine_discount_cleared(s.view(), s.pixel_cell, s.g, s.rows, s.cols, s.state, s.min_z, s.max_z,
                                           model, refine, kClearance, r.label, r.ground_points, r.obstacle_points,
                                           cache, scan);
  return r;
}

TEST(GroundRefineRuns, RunsOfPixelsPerCellGetTheLabelsAndCountsOfTheTwoCallsScanAfterScan) {
  const GroundModelParams model;
  const int rows = 29, cols = 41;
  std::vector<FloorEntry> cache_a(static_cast<std::size_t>(rows * cols)), cache_b(cache_a.size());
  int ground = 0, obstacles = 0;
  for (uint32_t scan = 1; scan <= 5; ++scan) {
    const RunScene s = run_scene(rows, cols, 900, 70 + scan, model.height_limit_m);
    const Labels expected = two_calls(s, cache_a, scan);
    const Labels got = fused(s, cache_b, scan);
    EXPECT_EQ(got.ground, expected.ground);
    EXPECT_EQ(got.label, expected.label);
    EXPECT_EQ(got.ground_points, expected.ground_points);
    EXPECT_EQ(got.obstacle_points, expected.obstacle_points);
    ground += expected.ground;
    for (uint8_t l : expected.label) obstacles += l == static_cast<uint8_t>(PointLabel::kObstacle) ? 1 : 0;
  }
  EXPECT_GT(ground, 0);  // both labels occur, so both outcomes were compared
  EXPECT_GT(obstacles, 0);
}

TEST(GroundRefineRuns, TheFloorCacheOffGivesTheSameLabels) {
  const GroundModelParams model;
  const RunScene s = run_scene(17, 23, 400, 5, model.height_limit_m);
  std::vector<FloorEntry> cache_a(s.cells()), cache_b(s.cells());
  EXPECT_EQ(fused(s, cache_b, 0), two_calls(s, cache_a, 0));
}

TEST(GroundRefineRuns, ACellCrowdedInManyRunsGetsTheSaturatedCounts) {
  // Cell 7 of a 4 x 4 map is met in 700 runs of 100 pixels, 70 000 points (the uint16 counts saturate), split by
  // single pixels of cell 8 and of no cell; 30 000 of cell 7's points are overhead.
  const GroundModelParams model;
  RunScene s;
  s.rows = 4;
  s.cols = 4;
  for (int run = 0; run < 700; ++run) {
    for (int j = 0; j < 100; ++j) s.add(7, run < 300 ? 3.0f : 0.6f);
    s.add(run % 2 == 0 ? 8 : -1, 0.6f);
  }
  std::mt19937 rng(3);
  s.finish(rng, model.height_limit_m);
  s.g.assign(s.cells(), g_from_height(0.0f, model.height_limit_m));
  std::vector<FloorEntry> cache_a(s.cells()), cache_b(s.cells());
  const Labels expected = two_calls(s, cache_a, 1);
  EXPECT_EQ(expected.obstacle_points[7], 65535 - 30000);  // saturated, then the overhead points taken out
  EXPECT_EQ(fused(s, cache_b, 1), expected);
}

}  // namespace
}  // namespace drivable::pipeline
