// The per-cell passes of the fusion (bayes_decide) and of the output grid (write_output_grid) against brute-force
// versions of their contracts on random maps: large empty areas (skipped sixteen cells at a time) mixed with
// cells of every combination, and grid sizes that are not multiples of the vector widths.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "config/config.h"
#include "pipeline/stages/fusion.h"
#include "pipeline/stages/grid_output.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {
namespace {

// A 0/1 map with empty stretches and random stretches.
std::vector<uint8_t> patchy(std::size_t n, std::mt19937& rng, float density) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<uint8_t> m(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const bool busy = (i / 40) % 3 == 1;  // two thirds of the map in empty runs of 40 cells
    m[i] = busy && u(rng) < density ? 1 : 0;
  }
  return m;
}

TEST(FusionFastPaths, BayesDecisionEqualsTheCellByCellRule) {
  std::mt19937 rng(21);
  Posteriors post = Posteriors::uniform(0.7);
  post.p[1][0] = {0.8, 0.2};  // M2 more trusted when it says drivable: the codes do not all decide alike
  post.p[2][1] = {0.45, 0.55};
  const double lambda = 1.2;
  for (std::size_t n : {std::size_t{1}, std::size_t{15}, std::size_t{17}, std::size_t{1003}}) {
    const auto m1 = patchy(n, rng, 0.5f), m2 = patchy(n, rng, 0.6f), m3 = patchy(n, rng, 0.7f);
    std::vector<uint8_t> d(n, 9);
    std::vector<float> prob(n, -1.0f);
    FusionCounts counts;
    bayes_decide(m1, m2, m3, post, lambda, d, prob, counts);
    FusionCounts expected;
    for (std::size_t c = 0; c < n; ++c) {
      const std::array<int, kClassifiers> says{m1[c], m2[c], m3[c], m2[c] & m3[c]};
      if (!(m1[c] | m2[c] | m3[c])) {
        EXPECT_EQ(d[c], 0);
        EXPECT_EQ(prob[c], 0.0f);
        continue;
      }
      double p1 = 0.0, p2 = 0.0;
      for (std::size_t i = 0; i < kClassifiers; ++i) {
        const std::size_t j = says[i] ? 0 : 1;
        const double w = i == 3 ? lambda : 1.0;
        p1 += w * post.p[i][j][0];
        p2 += w * post.p[i][j][1];
      }
      const bool yes = p1 > p2;
      EXPECT_EQ(d[c], yes ? 1 : 0) << c;
      EXPECT_NEAR(prob[c], p1 / (p1 + p2), 1e-6) << c;
      ++expected.candidates;
      expected.drivable += yes;
      for (std::size_t i = 0; i < kClassifiers; ++i) {
        ++(yes ? expected.in_drivable : expected.in_other)[i][says[i] ? 0 : 1];
      }
    }
    EXPECT_EQ(counts.candidates, expected.candidates);
    EXPECT_EQ(counts.drivable, expected.drivable);
    EXPECT_EQ(counts.in_drivable, expected.in_drivable);
    EXPECT_EQ(counts.in_other, expected.in_other);
    if (n > 100) {
      EXPECT_GT(expected.drivable, 0);
    }
  }
}

TEST(PerceptionGridFastPath, OutputClassesAndHeightsEqualTheFirstMatchRule) {
  config::GridConfig gc;
  gc.rows = 13;
  gc.cols = 7;  // 91 cells: not a multiple of 4 or 16
  config::Config config;
  config.grid = gc;
  PerceptionBuffers b;
  b.allocate(config, 2, 2, 1);
  OutputGrid grid;
  grid.allocate(gc);
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> bit(0, 3), state(0, 2), points(0, 2);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (std::size_t c = 0; c < b.obstacle_cell.size(); ++c) {
    b.obstacle_cell[c] = bit(rng) == 0;
    b.step_cell[c] = bit(rng) == 0;
    b.drivable[c] = bit(rng) < 2;
    b.cell_state[c] = static_cast<uint8_t>(state(rng));
    b.cell_ground_points[c] = static_cast<uint16_t>(points(rng));
    b.ground_g[c] = bit(rng) == 0 ? 0.0f : 255.0f * u(rng);
    b.drivable_probability[c] = u(rng);
  }
  constexpr float kH = 5.0f;
  write_output_grid(b, kH, grid);
  for (std::size_t c = 0; c < grid.cells(); ++c) {
    CellClass expected = CellClass::kUnknown;
    if (b.obstacle_cell[c]) {
      expected = CellClass::kObstacle;
    } else if (b.step_cell[c]) {
      expected = CellClass::kGroundNotDrivable;
    } else if (b.drivable[c]) {
      expected = CellClass::kDrivable;
    } else if (b.cell_state[c] == static_cast<uint8_t>(CellState::kGround) || b.cell_ground_points[c] > 0) {
      expected = CellClass::kGroundNotDrivable;
    }
    EXPECT_EQ(grid.cls[c], static_cast<uint8_t>(expected)) << c;
    if (b.ground_g[c] > 0.0f) {
      EXPECT_NEAR(grid.height_m[c], b.ground_g[c] * kH / 255.0f - 0.5f * kH, 1e-5f) << c;
    } else {
      EXPECT_TRUE(std::isnan(grid.height_m[c])) << c;
    }
    EXPECT_EQ(grid.confidence[c], b.drivable_probability[c]);
  }
}

TEST(FusionFastPaths, MovedPreviousAreaEqualsTheCellByCellTransform) {
  // Reference: every target cell takes the source cell under its centre moved by the motion (floor, as the header
  // says), 0 outside the grid. The fast path only visits rows / columns whose source can be in the set cells' box.
  const GridShape grid{151, 101, 0.2f, 50, 50};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> shift(-3.0, 3.0), turn(-0.6, 0.6);
  std::vector<uint8_t> previous(grid.cells(), 0), moved(grid.cells()), expected(grid.cells());
  for (int r = 60; r < 110; ++r)
    for (int c = 30; c < 70; ++c) previous[static_cast<std::size_t>(grid.index(r, c))] = (r * 7 + c * 3) % 5 != 0;
  for (int trial = 0; trial < 40; ++trial) {
    const PlanarMotion m{shift(rng), shift(rng), trial == 0 ? 0.0 : turn(rng)};
    const float c = static_cast<float>(std::cos(m.yaw)), s = static_cast<float>(std::sin(m.yaw));
    for (int r = 0; r < grid.rows; ++r) {
      for (int col = 0; col < grid.cols; ++col) {
        const float x = grid.centre_x(r), y = grid.centre_y(col);
        const float px = c * x - s * y + static_cast<float>(m.x), py = s * x + c * y + static_cast<float>(m.y);
        const float inv = 1.0f / grid.cell_m;
        const int qr = static_cast<int>(std::floor(px * inv)) + grid.vehicle_row;
        const int qc = static_cast<int>(std::floor(py * inv)) + grid.vehicle_col;
        expected[static_cast<std::size_t>(grid.index(r, col))] =
            grid.contains(qr, qc) ? previous[static_cast<std::size_t>(grid.index(qr, qc))] : uint8_t{0};
      }
    }
    move_previous(previous, grid, m, moved);
    ASSERT_EQ(moved, expected) << "motion " << m.x << ", " << m.y << ", " << m.yaw;
  }
  // An empty previous area moves to an empty one.
  std::fill(previous.begin(), previous.end(), uint8_t{0});
  move_previous(previous, grid, PlanarMotion{1.0, 0.5, 0.1}, moved);
  EXPECT_EQ(std::count(moved.begin(), moved.end(), uint8_t{1}), 0);
}

}  // namespace
}  // namespace drivable::pipeline
