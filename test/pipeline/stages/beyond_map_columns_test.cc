// label_beyond_map walks a column only up to its last point outside the map (ground_refine.h): the labels must be
// those of the full walk written from the header's contract, on random images where most columns have no such point
// and some have several, at any row.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/ground_refine.h"

namespace drivable::pipeline {
namespace {

constexpr auto kGround = static_cast<uint8_t>(PointLabel::kGround);
constexpr auto kObstacle = static_cast<uint8_t>(PointLabel::kObstacle);

// The contract: walking each column from row 0 up, a point outside the map is ground when it lies within
// point_ground_m + beyond_grade * run of the line through the last two ground points below it (slope clamped), with
// both farther than the one before; every ground point (inside, or outside and labelled ground) farther than the
// last one becomes the newest of the two.
std::vector<uint8_t> full_walk(const PointsView& p, const std::vector<int32_t>& cell, std::vector<uint8_t> label, int rows,
                               int cols, const GroundModelParams& model, const GroundRefineParams& params) {
  for (int c = 0; c < cols; ++c) {
    float d1 = 0, z1 = 0, d2 = 0, z2 = 0;
    int seen = 0;
    for (int r = 0; r < rows; ++r) {
      const auto i = static_cast<std::size_t>(r * cols + c);
      if (!(p.range_m[i] > 0.0f)) continue;
      const bool inside = cell[i] >= 0;
      if (inside && label[i] != kGround) continue;
      const float d = std::sqrt(p.x[i] * p.x[i] + p.y[i] * p.y[i]), z = p.z[i];
      if (!inside) {
        bool ground = false;
        if (seen >= 2 && d > d2 && d2 > d1) {
          const float slope = std::clamp((z2 - z1) / (d2 - d1), -params.max_beyond_slope, params.max_beyond_slope);
          const float run = d - d2;
          ground = std::fabs(z - (z2 + slope * run)) <= model.point_ground_m + params.beyond_grade * run;
        }
        label[i] = ground ? kGround : kObstacle;
        if (!ground) continue;
      } else if (!(d > d2)) {
        continue;
      }
      d1 = d2, z1 = z2, d2 = d, z2 = z;
      ++seen;
    }
  }
  return label;
}

TEST(BeyondMapColumns, WalkingToTheLastOutsidePointGivesTheFullWalksLabels) {
  constexpr int kRows = 24, kCols = 37;
  const GroundModelParams model;
  const GroundRefineParams params;
  for (unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> x, y, z, range;
    std::vector<int32_t> cell;
    std::vector<uint8_t> label;
    for (int r = 0; r < kRows; ++r) {
      for (int c = 0; c < kCols; ++c) {
        const float d = 2.0f + 3.0f * static_cast<float>(r) + u(rng);  // farther up the column
        x.push_back(d), y.push_back(0.1f * u(rng)), z.push_back(0.04f * d * (c % 3 == 0 ? 1.0f : 0.0f) + 0.1f * u(rng));
        range.push_back(u(rng) < 0.1f ? 0.0f : d);
        const bool outside = c % 5 == 1 && u(rng) < 0.4f;  // a fifth of the columns have outside points
        cell.push_back(outside ? -1 : r * kCols + c);
        label.push_back(outside ? uint8_t{0} : (u(rng) < 0.7f ? kGround : kObstacle));
      }
    }
    const PointsView p{x, y, z, range};
    const std::vector<uint8_t> expected = full_walk(p, cell, label, kRows, kCols, model, params);
    std::vector<ColumnGround> columns(kCols);
    std::vector<uint8_t> got = label;
    const int ground = label_beyond_map(p, cell, kRows, kCols, model, params, got, columns);
    EXPECT_EQ(got, expected);
    int expected_ground = 0, outside = 0;
    for (std::size_t i = 0; i < cell.size(); ++i) {
      if (cell[i] < 0 && range[i] > 0.0f) {
        ++outside;
        expected_ground += expected[i] == kGround;
      }
    }
    EXPECT_EQ(ground, expected_ground);
    EXPECT_GT(expected_ground, 0);
    EXPECT_LT(expected_ground, outside);
  }
}

}  // namespace
}  // namespace drivable::pipeline
