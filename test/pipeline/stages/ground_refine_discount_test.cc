// label_refine_discount_cleared (ground_refine.h) against the two calls it fuses, label_and_refine_points_cleared
// and discount_overhead_obstacles, on random scenes with points high above the ground model, scan after scan (the
// window-floor cache is kept between calls), and on crowded cells where the counts of the two calls saturate.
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

using Scene = test::CellScene;

// Points on a band of cells: ground, raised ground, walls, and overhead points above the clearance.
Scene random_scene(int rows, int cols, std::size_t points, unsigned seed, float height_limit_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Scene s;
  s.rows = rows;
  s.cols = cols;
  std::uniform_int_distribution<int> cell_of(0, static_cast<int>(s.cells()) / 2);
  for (std::size_t i = 0; i < points; ++i) {
    const bool outside = u(rng) < 0.1f;
    s.pixel_cell.push_back(outside ? -1 : cell_of(rng));
    s.x.push_back(0.0f);
    s.y.push_back(0.0f);
    const float r = u(rng);
    s.z.push_back(r < 0.6f ? 0.2f * u(rng) - 0.1f : (r < 0.8f ? 0.5f * u(rng) : 5.0f * u(rng)));
    s.range.push_back(10.0f);
  }
  s.min_z.assign(s.cells(), std::numeric_limits<float>::infinity());
  s.max_z.assign(s.cells(), -std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < points; ++i) {
    if (s.pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(s.pixel_cell[i]);
    s.min_z[c] = std::min(s.min_z[c], s.z[i]);
    s.max_z[c] = std::max(s.max_z[c], s.z[i]);
  }
  s.state.assign(s.cells(), 0);
  for (std::size_t c = 0; c < s.cells(); ++c) {
    if (s.min_z[c] <= s.max_z[c]) s.state[c] = s.max_z[c] - s.min_z[c] > 0.15f ? kObstacleCell : kGroundCell;
  }
  s.g.assign(s.cells(), 0.0f);
  for (float& v : s.g) v = u(rng) < 0.3f ? 0.0f : g_from_height(0.3f * u(rng) - 0.1f, height_limit_m);
  return s;
}

struct Result {
  int ground = 0;
  std::vector<uint8_t> label;
  std::vector<uint16_t> ground_points, obstacle_points;
};

Result two_calls(const Scene& s, const GroundModelParams& model, const GroundRefineParams& refine,
                 std::vector<FloorEntry>& cache, uint32_t scan) {
  Result r{0, std::vector<uint8_t>(s.pixel_cell.size(), 7), std::vector<uint16_t>(s.cells(), 0),
           std::vector<uint16_t>(s.cells(), 0)};
  r.ground = label_and_refine_points_cleared(s.view(), s.pixel_cell, s.g, s.rows, s.cols, s.state, s.min_z, s.max_z,
                                             model, refine, r.label, r.ground_points, r.obstacle_points, cache, scan);
  discount_overhead_obstacles(s.view(), s.pixel_cell, s.g, model, kClearance, r.label, r.obstacle_points);
  return r;
}

Result fused(const Scene& s, const GroundModelParams& model, const GroundRefineParams& refine,
             std::vector<FloorEntry>& cache, uint32_t scan) {
  Result r{0, std::vector<uint8_t>(s.pixel_cell.size(), 7), std::vector<uint16_t>(s.cells(), 0),
           std::vector<uint16_t>(s.cells(), 0)};
  r.ground = label_refine_discount_cleared(s.view(), s.pixel_cell, s.g, s.rows, s.cols, s.state, s.min_z, s.max_z,
                                           model, refine, kClearance, r.label, r.ground_points, r.obstacle_points,
                                           cache, scan);
  return r;
}

void expect_same(const Result& got, const Result& expected) {
  EXPECT_EQ(got.ground, expected.ground);
  EXPECT_EQ(got.label, expected.label);
  EXPECT_EQ(got.ground_points, expected.ground_points);
  EXPECT_EQ(got.obstacle_points, expected.obstacle_points);
}

TEST(GroundRefineDiscount, EqualsLabelAndRefineThenTheOverheadDiscountScanAfterScan) {
  const GroundModelParams model;
  const GroundRefineParams refine;
  const int rows = 37, cols = 53;
  std::vector<FloorEntry> cache_a(static_cast<std::size_t>(rows * cols)), cache_b(cache_a.size());
  int discounted = 0;
  for (uint32_t scan = 1; scan <= 4; ++scan) {
    const Scene s = random_scene(rows, cols, 5000, 300 + scan, model.height_limit_m);
    const Result expected = two_calls(s, model, refine, cache_a, scan);
    expect_same(fused(s, model, refine, cache_b, scan), expected);
    // Points the discount took out: the obstacle counts before it exceed those after it.
    std::vector<uint8_t> label(s.pixel_cell.size());
    std::vector<uint16_t> g_pts(s.cells(), 0), o_pts(s.cells(), 0);
    label_and_refine_points_cleared(s.view(), s.pixel_cell, s.g, rows, cols, s.state, s.min_z, s.max_z, model, refine,
                                    label, g_pts, o_pts, cache_a, scan);
    for (std::size_t c = 0; c < s.cells(); ++c) discounted += o_pts[c] - expected.obstacle_points[c];
  }
  EXPECT_GT(discounted, 0);  // the discount did take points out, so the fused skip was compared
}

TEST(GroundRefineDiscount, CrowdedCellsGetTheSaturatedCountsOfTheTwoCalls) {
  // One cell of a 5 x 5 map with 70 000 obstacle points, 40 000 of them above the clearance: the two calls count
  // 65 535 (saturated) and then take 40 000 out; counting only the others would give 30 000.
  const GroundModelParams model;
  const GroundRefineParams refine;
  for (const std::size_t high : {std::size_t{40000}, std::size_t{22000}, std::size_t{100}}) {
    Scene s;
    s.rows = 5;
    s.cols = 5;
    s.g.assign(25, g_from_height(0.0f, model.height_limit_m));
    s.state.assign(25, kObstacleCell);
    s.min_z.assign(25, 0.6f);
    s.max_z.assign(25, 3.0f);
    for (std::size_t i = 0; i < 70000; ++i) {
      s.x.push_back(0.0f);
      s.y.push_back(0.0f);
      s.range.push_back(1.0f);
      s.pixel_cell.push_back(12);
      s.z.push_back(i < high ? 3.0f : 0.6f);
    }
    std::vector<FloorEntry> cache_a(25), cache_b(25);
    const Result expected = two_calls(s, model, refine, cache_a, 1);
    if (high == 40000) {
      EXPECT_EQ(expected.obstacle_points[12], 65535 - 40000);
    }
    expect_same(fused(s, model, refine, cache_b, 1), expected);
  }
}

}  // namespace
}  // namespace drivable::pipeline
