// The restricted and fused ground passes (init_reference_touched, label_and_refine_points) against the full passes
// they replace, and the vector paths of the extremum filter and of the window floor against one-cell versions
// written from the contracts in ground_model.h / ground_refine.h, on random grids and point sets reused over several
// scans (the restricted passes keep state between calls).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/ground_refine.h"
#include "test/support/cell_scene.h"
#include "test/support/equation7_reference.h"

namespace drivable::pipeline {
namespace {

constexpr auto kGroundCell = static_cast<uint8_t>(CellState::kGround);
constexpr auto kObstacleCell = static_cast<uint8_t>(CellState::kObstacle);
constexpr auto kGroundLabel = static_cast<uint8_t>(PointLabel::kGround);

// A random scene on a rows x cols map: points with a cell (or -1), the Max-Min statistics of their cells (some
// cells tall obstacles) and a ground model with unknown cells.
using Scene = test::CellScene;

Scene random_scene(int rows, int cols, std::size_t points, unsigned seed, float height_limit_m) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Scene s;
  s.rows = rows;
  s.cols = cols;
  const auto cells = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  // Points crowd a band of cells (as rings do) so that cells hold several points.
  std::uniform_int_distribution<int> cell_of(0, static_cast<int>(cells) - 1);
  for (std::size_t i = 0; i < points; ++i) {
    const bool outside = u(rng) < 0.1f;
    s.pixel_cell.push_back(outside ? -1 : cell_of(rng) % std::max(1, static_cast<int>(cells) / 3));
    s.x.push_back(0.0f);
    s.y.push_back(0.0f);
    // Heights around the ground with some raised and some high points (walls, car bodies).
    const float r = u(rng);
    s.z.push_back(r < 0.7f ? 0.2f * u(rng) - 0.1f : (r < 0.9f ? 0.5f * u(rng) : 2.0f * u(rng)));
    s.range.push_back(outside && u(rng) < 0.5f ? 0.0f : 10.0f);
  }
  s.min_z.assign(cells, std::numeric_limits<float>::infinity());
  s.max_z.assign(cells, -std::numeric_limits<float>::infinity());
  for (std::size_t i = 0; i < points; ++i) {
    if (s.pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(s.pixel_cell[i]);
    s.min_z[c] = std::min(s.min_z[c], s.z[i]);
    s.max_z[c] = std::max(s.max_z[c], s.z[i]);
  }
  s.state.assign(cells, 0);
  for (std::size_t c = 0; c < cells; ++c) {
    if (s.min_z[c] <= s.max_z[c]) s.state[c] = s.max_z[c] - s.min_z[c] > 0.15f ? kObstacleCell : kGroundCell;
  }
  s.g.assign(cells, 0.0f);
  for (float& v : s.g) v = u(rng) < 0.3f ? 0.0f : g_from_height(0.3f * u(rng) - 0.1f, height_limit_m);
  return s;
}

TEST(GroundReferenceTouched, EqualsTheFullPassScanAfterScan) {
  const GroundModelParams params;
  const int rows = 37, cols = 53;
  const auto cells = static_cast<std::size_t>(rows * cols);
  std::vector<uint16_t> low_count(cells, 0), full_count(cells, 0);
  std::vector<float> g(cells, 0.0f), full_g(cells, 0.0f);
  std::vector<int32_t> touched(cells, 0);
  std::size_t previous = 0;
  for (unsigned scan = 0; scan < 4; ++scan) {
    // Each scan has other points in other cells: the cells of the last scan must be cleared.
    const Scene s = random_scene(rows, cols, 900 + 300 * scan, 17 + scan, params.height_limit_m);
    init_reference(s.view(), s.pixel_cell, s.state, s.min_z, params, full_count, full_g);
    previous = init_reference_touched(s.view(), s.pixel_cell, s.state, s.min_z, params, low_count, g, touched, previous);
    ASSERT_EQ(g, full_g) << "scan " << scan;
    ASSERT_EQ(low_count, full_count) << "scan " << scan;
    // The list holds exactly the cells with a low point, once each.
    std::vector<int32_t> listed(touched.begin(), touched.begin() + static_cast<std::ptrdiff_t>(previous));
    std::sort(listed.begin(), listed.end());
    std::vector<int32_t> expected;
    for (std::size_t c = 0; c < cells; ++c) {
      if (full_count[c] > 0) expected.push_back(static_cast<int32_t>(c));
    }
    ASSERT_EQ(listed, expected) << "scan " << scan;
    EXPECT_GT(previous, 50u);
  }
}

// The three passes the fused one replaces, on copies of the label and count buffers.
struct Labels {
  std::vector<uint8_t> label;
  std::vector<uint16_t> ground, obstacle;
  int ground_points = 0;
};

Labels three_passes(const Scene& s, const GroundModelParams& model, const GroundRefineParams& refine, uint32_t scan) {
  Labels out;
  const auto cells = s.g.size();
  out.label.assign(s.pixel_cell.size(), 9);
  out.ground.assign(cells, 7);
  out.obstacle.assign(cells, 7);
  std::vector<float> floor(cells, 0.0f);
  std::vector<uint32_t> stamp(cells, 0u);
  out.ground_points = label_points(s.view(), s.pixel_cell, s.g, model, out.label, out.ground, out.obstacle);
  out.ground_points -= reject_raised_ground(s.view(), s.pixel_cell, s.g, s.rows, s.cols, model, refine, out.label,
                                            out.ground, out.obstacle, floor, stamp, scan);
  out.ground_points -= split_obstacle_cells(s.view(), s.pixel_cell, s.state, s.min_z, s.max_z, model, refine,
                                            out.label, out.ground, out.obstacle);
  return out;
}

Labels fused(const Scene& s, const GroundModelParams& model, const GroundRefineParams& refine,
             std::vector<FloorEntry>& cache, uint32_t scan) {
  Labels out;
  out.label.assign(s.pixel_cell.size(), 9);
  out.ground.assign(s.g.size(), 7);
  out.obstacle.assign(s.g.size(), 7);
  out.ground_points = label_and_refine_points(s.view(), s.pixel_cell, s.g, s.rows, s.cols, s.state, s.min_z, s.max_z,
                                              model, refine, out.label, out.ground, out.obstacle, cache, scan);
  return out;
}

TEST(GroundLabelAndRefine, EqualsLabelPointsThenTheTwoRefinements) {
  const GroundModelParams model;
  const GroundRefineParams refine;
  // 41 x 66: interior cells take the vector window floor, border cells the general one.
  const int rows = 41, cols = 66;
  std::vector<FloorEntry> cache(static_cast<std::size_t>(rows * cols));
  int relabelled_by_refinements = 0;
  for (uint32_t scan = 1; scan <= 4; ++scan) {
    // A new model each scan: floors cached in the previous scan must not be used.
    const Scene s = random_scene(rows, cols, 6000, 100 + scan, model.height_limit_m);
    const Labels expected = three_passes(s, model, refine, 1);
    const Labels got = fused(s, model, refine, cache, scan);
    ASSERT_EQ(got.label, expected.label) << "scan " << scan;
    ASSERT_EQ(got.ground, expected.ground) << "scan " << scan;
    ASSERT_EQ(got.obstacle, expected.obstacle) << "scan " << scan;
    EXPECT_EQ(got.ground_points, expected.ground_points);
    std::vector<uint8_t> eq4(s.pixel_cell.size());
    std::vector<uint16_t> a(s.g.size()), b(s.g.size());
    relabelled_by_refinements += label_points(s.view(), s.pixel_cell, s.g, model, eq4, a, b) - expected.ground_points;
  }
  EXPECT_GT(relabelled_by_refinements, 0);  // the refinements did change labels, so they were compared
  // Scan 0 disables the cache and gives the same result.
  const Scene s = random_scene(rows, cols, 3000, 7, model.height_limit_m);
  const Labels expected = three_passes(s, model, refine, 1);
  const Labels got = fused(s, model, refine, cache, 0);
  EXPECT_EQ(got.label, expected.label);
  EXPECT_EQ(got.ground, expected.ground);
  EXPECT_EQ(got.obstacle, expected.obstacle);
}

TEST(GroundLabelAndRefine, ACrowdedCellGetsTheSaturatedCountsOfTheThreePasses) {
  // 70 000 points in one cell of a 5 x 5 map: the ground count of label_points saturates at 65 535 before the
  // refinements take some of it away, so the fused pass must fall back to get the same counts.
  const GroundModelParams model;
  const GroundRefineParams refine;
  Scene s;
  s.rows = 5;
  s.cols = 5;
  const std::size_t n = 70000;
  s.g.assign(25, g_from_height(0.0f, model.height_limit_m));
  s.state.assign(25, kGroundCell);
  s.min_z.assign(25, 0.0f);
  s.max_z.assign(25, 0.12f);
  for (std::size_t i = 0; i < n; ++i) {
    s.x.push_back(0.0f);
    s.y.push_back(0.0f);
    s.range.push_back(1.0f);
    s.pixel_cell.push_back(12);
    s.z.push_back(i % 50 == 0 ? 0.12f : 0.01f);
  }
  s.g[6] = g_from_height(-0.2f, model.height_limit_m);  // a low neighbour: the points at 0.12 m rise 0.32 m above it
  std::vector<FloorEntry> cache(25);
  const Labels expected = three_passes(s, model, refine, 1);
  const Labels got = fused(s, model, refine, cache, 1);
  EXPECT_EQ(expected.ground[12], static_cast<uint16_t>(65535 - n / 50));  // saturated, then the raised points taken away
  EXPECT_EQ(got.ground, expected.ground);
  EXPECT_EQ(got.obstacle, expected.obstacle);
  EXPECT_EQ(got.label, expected.label);
}

TEST(GroundRefineFastPaths, RaisedGroundUsesTheLowestPositiveModelOfThe5x5Window) {
  // reject_raised_ground against its contract with a brute-force window, on a grid large enough for the vector
  // window of interior cells.
  const GroundModelParams model;
  const GroundRefineParams refine;
  const int rows = 23, cols = 37;
  const Scene s = random_scene(rows, cols, 4000, 3, model.height_limit_m);
  std::vector<uint8_t> label(s.pixel_cell.size());
  std::vector<uint16_t> ground(s.g.size()), obstacle(s.g.size());
  label_points(s.view(), s.pixel_cell, s.g, model, label, ground, obstacle);
  const std::vector<uint8_t> eq4 = label;
  std::vector<float> floor(s.g.size());
  std::vector<uint32_t> stamp(s.g.size());
  reject_raised_ground(s.view(), s.pixel_cell, s.g, rows, cols, model, refine, label, ground, obstacle, floor, stamp, 5);
  const float max_rise_g = refine.max_rise_m * 255.0f / model.height_limit_m;
  int raised = 0;
  for (std::size_t i = 0; i < label.size(); ++i) {
    if (eq4[i] != kGroundLabel) {
      ASSERT_EQ(label[i], eq4[i]);
      continue;
    }
    const int r = s.pixel_cell[i] / cols, c = s.pixel_cell[i] % cols;
    float lo = std::numeric_limits<float>::infinity();
    for (int rr = std::max(0, r - 2); rr <= std::min(rows - 1, r + 2); ++rr) {
      for (int cc = std::max(0, c - 2); cc <= std::min(cols - 1, c + 2); ++cc) {
        const float v = s.g[static_cast<std::size_t>(rr * cols + cc)];
        if (v > 0.0f) lo = std::min(lo, v);
      }
    }
    const bool is_raised = g_from_height(s.z[i], model.height_limit_m) - lo > max_rise_g;
    raised += is_raised;
    ASSERT_EQ(label[i], is_raised ? static_cast<uint8_t>(PointLabel::kObstacle) : kGroundLabel) << i;
  }
  EXPECT_GT(raised, 0);
}

TEST(GroundModelFastPaths, ExtremumFilterEqualsTheOneCellEquation7BitForBit) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int rows = 40, cols = 61;  // interior columns 7..53: the four-cell path plus a scalar tail
  std::vector<float> src(static_cast<std::size_t>(rows * cols));
  for (float& v : src) v = u(rng) < 0.3f ? 0.0f : 100.0f + 10.0f * u(rng) + (u(rng) < 0.3f ? 3.0f : 0.0f);
  std::vector<float> dst(src.size(), -1.0f);
  extremum_filter(src, rows, cols, 3, 7, dst);
  int changed = 0;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const auto i = static_cast<std::size_t>(r * cols + c);
      const float expected = test::equation7(src, rows, cols, r, c, 3, 7);
      ASSERT_EQ(dst[i], expected) << r << "," << c;
      changed += dst[i] != src[i];
    }
  }
  EXPECT_GT(changed, 20);
}

}  // namespace
}  // namespace drivable::pipeline
