// project_points computes the cells four points at a time (vector division and floor): its pixel_cell must be
// GridShape::cell_of of every point with a return, also on cell borders, at -0, far outside the grid and for
// non-finite coordinates, and its statistics those of the points binned one by one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/elevation_map.h"

namespace drivable::pipeline {
namespace {

TEST(ElevationFastPaths, ProjectedCellsEqualCellOfOnBordersAndOddValues) {
  const GridShape grid{50, 75, 0.2f, 20, 37};
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> x, y, z, range;
  const auto add = [&](float px, float py, float r) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(0.01f * static_cast<float>(x.size() % 37));
    range.push_back(r);
  };
  // Hand-picked: cell borders (multiples of 0.2 m and their neighbours in float), -0, the grid's edges, far away,
  // non-finite coordinates and ranges.
  const std::vector<float> odd{0.0f, -0.0f, 0.2f, -0.2f, 0.4f, 0.6f, -0.6f, std::nextafter(0.2f, 0.0f),
                               std::nextafter(-0.2f, 0.0f), -4.0f, -4.0001f, 5.9999f, 6.0f, -7.4f, -7.4001f,
                               7.6f, 7.5999f, 1e9f, -1e9f, 3e9f, -3e9f, kInf, -kInf, kNan, 1e-30f, -1e-30f};
  for (float a : odd) {
    for (float b : odd) add(a, b, 1.0f);
  }
  for (float r : {0.0f, -1.0f, kNan, kInf}) add(1.0f, 1.0f, r);
  // Random points around and beyond the grid.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-12.0f, 12.0f);
  for (int i = 0; i < 4001; ++i) add(u(rng), u(rng), i % 13 == 0 ? 0.0f : 5.0f);  // 4001: a scalar tail
  const PointsView points{x, y, z, range};
  const auto cells = grid.cells();
  std::vector<float> min_z(cells), max_z(cells);
  std::vector<uint16_t> count(cells);
  std::vector<int32_t> pixel_cell(x.size(), 12345);
  const int inside = project_points(points, grid, pixel_cell, CellStats{min_z, max_z, count});

  std::vector<float> want_min(cells, kInf), want_max(cells, -kInf);
  std::vector<uint16_t> want_count(cells, 0);
  int want_inside = 0, outside = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    // Beyond 2^30 cells (and for NaN) cell_of would convert an out-of-range float to int; such points are outside.
    constexpr float kLimit = 1073741824.0f;  // 2^30
    const bool representable = std::fabs(x[i] / grid.cell_m) < kLimit && std::fabs(y[i] / grid.cell_m) < kLimit;
    const int want = range[i] > 0.0f && representable ? grid.cell_of(x[i], y[i]) : -1;
    ASSERT_EQ(pixel_cell[i], want) << "x " << x[i] << " y " << y[i] << " range " << range[i];
    if (want < 0) {
      ++outside;
      continue;
    }
    const auto c = static_cast<std::size_t>(want);
    want_min[c] = std::min(want_min[c], z[i]);
    want_max[c] = std::max(want_max[c], z[i]);
    ++want_count[c];
    ++want_inside;
  }
  EXPECT_EQ(inside, want_inside);
  EXPECT_EQ(min_z, want_min);
  EXPECT_EQ(max_z, want_max);
  EXPECT_EQ(count, want_count);
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 500);
}

}  // namespace
}  // namespace drivable::pipeline
