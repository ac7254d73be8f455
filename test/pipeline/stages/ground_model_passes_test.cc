// The per-cell passes of the ground model (dilation, extremum filter, step marking) against brute-force versions
// written from their contracts in ground_model.h, on random grids with unknown cells and ties and with sizes that
// are not multiples of the vector widths (the fast passes work four or sixteen cells at a time and keep a ring of
// rows).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {
namespace {

// Grey levels from a few values (ties are common, as after the dilation) with a share of unknown (0) cells.
std::vector<float> random_grid(int rows, int cols, unsigned seed, float unknown_share) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> level(0, 5);
  std::vector<float> g(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols));
  for (float& v : g) v = u(rng) < unknown_share ? 0.0f : 120.0f + 1.5f * static_cast<float>(level(rng)) + (u(rng) < 0.3f ? u(rng) : 0.0f);
  return g;
}

struct Size {
  int rows, cols;
};
constexpr std::array<Size, 5> kSizes{{{1, 1}, {3, 4}, {6, 5}, {23, 37}, {41, 66}}};

TEST(GroundModelFastPaths, DilationEqualsTheBruteForceWindowMinimum) {
  for (const Size s : kSizes) {
    for (float unknown : {0.3f, 0.9f}) {
      const std::vector<float> src = random_grid(s.rows, s.cols, 5, unknown);
      std::vector<float> dst(src.size(), -1.0f), scratch(src.size(), -2.0f);
      dilate_unknown(src, s.rows, s.cols, scratch, dst);
      int filled = 0;
      for (int r = 0; r < s.rows; ++r) {
        for (int c = 0; c < s.cols; ++c) {
          const float v = src[static_cast<std::size_t>(r * s.cols + c)];
          float expected = v;
          if (v == 0.0f) {
            float m = std::numeric_limits<float>::infinity();
            for (int rr = std::max(0, r - 2); rr <= std::min(s.rows - 1, r + 2); ++rr) {
              for (int cc = std::max(0, c - 2); cc <= std::min(s.cols - 1, c + 2); ++cc) {
                const float w = src[static_cast<std::size_t>(rr * s.cols + cc)];
                if (w > 0.0f) m = std::min(m, w);
              }
            }
            expected = std::isinf(m) ? 0.0f : m;
            filled += expected > 0.0f;
          }
          ASSERT_EQ(dst[static_cast<std::size_t>(r * s.cols + c)], expected) << s.rows << "x" << s.cols << " " << r << "," << c;
        }
      }
      if (s.rows * s.cols > 100) {
        EXPECT_GT(filled, 0);
      }
    }
  }
}

// Eq. 7 as the header states it, in double precision.
double eq7(const std::vector<float>& src, int rows, int cols, int r, int c, bool& filtered) {
  const float centre = src[static_cast<std::size_t>(r * cols + c)];
  filtered = false;
  if (centre <= 0.0f) return centre;
  std::vector<double> v;
  for (int a : {-7, -3, 3, 7}) {
    if (c + a >= 0 && c + a < cols && src[static_cast<std::size_t>(r * cols + c + a)] > 0.0f) {
      v.push_back(src[static_cast<std::size_t>(r * cols + c + a)]);
    }
    if (r + a >= 0 && r + a < rows && src[static_cast<std::size_t>((r + a) * cols + c)] > 0.0f) {
      v.push_back(src[static_cast<std::size_t>((r + a) * cols + c)]);
    }
  }
  if (v.size() < 2) return centre;
  const double lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
  if (centre < hi && centre > lo) return centre;
  filtered = true;
  double sum = 0.0;
  for (double x : v) sum += x;
  const double ave = sum / static_cast<double>(v.size());
  double wsum = 0.0, acc = 0.0;
  for (double x : v) {
    const double w = 1.0 / ((std::fabs(x - ave) + 1e-3) * (std::fabs(x - ave) + 1e-3));
    wsum += w;
    acc += w * x;
  }
  return acc / wsum;
}

TEST(GroundModelFastPaths, ExtremumFilterEqualsEquation7OnEveryCell) {
  for (const Size s : kSizes) {
    for (float unknown : {0.2f, 0.7f}) {
      const std::vector<float> src = random_grid(s.rows, s.cols, 9, unknown);
      std::vector<float> dst(src.size(), -1.0f);
      extremum_filter(src, s.rows, s.cols, 3, 7, dst);
      int filtered_cells = 0;
      for (int r = 0; r < s.rows; ++r) {
        for (int c = 0; c < s.cols; ++c) {
          bool filtered = false;
          const double expected = eq7(src, s.rows, s.cols, r, c, filtered);
          const float got = dst[static_cast<std::size_t>(r * s.cols + c)];
          if (filtered) {
            ++filtered_cells;
            ASSERT_NEAR(got, expected, 1e-3) << s.rows << "x" << s.cols << " " << r << "," << c;
          } else {
            ASSERT_EQ(got, static_cast<float>(expected)) << s.rows << "x" << s.cols << " " << r << "," << c;
          }
        }
      }
      if (s.rows >= 23) {
        EXPECT_GT(filtered_cells, 0);
      }
    }
  }
}

TEST(GroundModelFastPaths, StepMarksEqualTheBruteForcePairs) {
  const GroundModelParams p;
  const float limit1 = p.max_step_m * 255.0f / p.height_limit_m, limit2 = p.max_step2_m * 255.0f / p.height_limit_m;
  for (const Size s : kSizes) {
    const std::vector<float> g = random_grid(s.rows, s.cols, 13, 0.2f);
    std::vector<uint8_t> step(g.size(), 9);
    const int marked = mark_steps(g, s.rows, s.cols, p, step);
    std::vector<uint8_t> expected(g.size(), 0);
    const auto mark = [&](int r0, int c0, int dr, int dc, int span, float limit) {
      const int r1 = r0 + dr * span, c1 = c0 + dc * span;
      if (r1 >= s.rows || c1 >= s.cols) return;
      const float a = g[static_cast<std::size_t>(r0 * s.cols + c0)], b = g[static_cast<std::size_t>(r1 * s.cols + c1)];
      if (!(a > 0.0f && b > 0.0f && std::fabs(a - b) > limit)) return;
      const float low = std::min(a, b);
      for (int k = 0; k <= span; ++k) {
        const auto i = static_cast<std::size_t>((r0 + dr * k) * s.cols + c0 + dc * k);
        if (g[i] - low > 0.5f * limit) expected[i] = 1;
      }
    };
    for (int r = 0; r < s.rows; ++r) {
      for (int c = 0; c < s.cols; ++c) {
        mark(r, c, 0, 1, 1, limit1);
        mark(r, c, 0, 1, 2, limit2);
        mark(r, c, 1, 0, 1, limit1);
        mark(r, c, 1, 0, 2, limit2);
      }
    }
    EXPECT_EQ(step, expected) << s.rows << "x" << s.cols;
    int count = 0;
    for (uint8_t e : expected) count += e;
    EXPECT_EQ(marked, count);
    if (s.rows >= 23) {
      EXPECT_GT(count, 0);
    }
  }
}

TEST(ElevationMapFastPaths, MaxMinClassesEqualTheCellRule) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<float> z(-0.5f, 0.5f);
  std::uniform_int_distribution<int> points(0, 2);
  for (std::size_t n : {std::size_t{3}, std::size_t{8}, std::size_t{45}}) {
    std::vector<float> mn(n), mx(n);
    std::vector<uint16_t> count(n);
    std::vector<uint8_t> state(n, 9);
    for (std::size_t c = 0; c < n; ++c) {
      count[c] = static_cast<uint16_t>(c % 9 == 0 ? 65535 : points(rng));
      mn[c] = count[c] ? z(rng) : std::numeric_limits<float>::infinity();
      mx[c] = count[c] ? mn[c] + 0.4f * std::fabs(z(rng)) : -std::numeric_limits<float>::infinity();
    }
    classify_cells(CellStats{mn, mx, count}, 0.15f, state);
    for (std::size_t c = 0; c < n; ++c) {
      const CellState expected = count[c] == 0 ? CellState::kUnknown
                                 : (mx[c] - mn[c] > 0.15f ? CellState::kObstacle : CellState::kGround);
      EXPECT_EQ(state[c], static_cast<uint8_t>(expected)) << c;
    }
  }
}

TEST(GroundModelFastPaths, ObstacleCellsFromMaxMinOrMoreObstaclePoints) {
  std::mt19937 rng(17);
  std::uniform_int_distribution<int> state(0, 2), few(0, 3);
  for (std::size_t n : {std::size_t{1}, std::size_t{16}, std::size_t{37}}) {
    std::vector<uint8_t> cell_state(n), obstacle(n, 9);
    std::vector<uint16_t> ground(n), other(n);
    for (std::size_t c = 0; c < n; ++c) {
      cell_state[c] = static_cast<uint8_t>(state(rng));
      ground[c] = static_cast<uint16_t>(c % 5 == 0 ? 65535 : few(rng));  // saturated counts compare as unsigned
      other[c] = static_cast<uint16_t>(c % 7 == 0 ? 65535 : few(rng));
    }
    mark_obstacle_cells(cell_state, ground, other, obstacle);
    int marked = 0;
    for (std::size_t c = 0; c < n; ++c) {
      const bool expected = cell_state[c] == static_cast<uint8_t>(CellState::kObstacle) || other[c] > ground[c];
      EXPECT_EQ(obstacle[c], expected ? 1 : 0) << c;
      marked += expected;
    }
    if (n > 16) {
      EXPECT_GT(marked, 0);
      EXPECT_LT(marked, static_cast<int>(n));
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline
