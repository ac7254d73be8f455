// side_deviations_counted (the s_d of Eq. 9 for eight pixels whose sides have any number of gaps) against the
// one-pixel definition written out here: per side the population variance of its gaps (sum in order, mean, sum of
// squared deviations in order; +inf below two gaps), the smaller of the two sides, its square root. Bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "pipeline/stages/smoothness_angles.h"
#include "test/support/gap_variance_reference.h"

namespace drivable::pipeline {
namespace {

uint32_t bits(float v) {
  uint32_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

TEST(RoadSideDeviations, EightPixelsWithTheirOwnGapCountsMatchTheOnePixelDefinition) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> gap(0.001f, 0.3f);
  std::uniform_int_distribution<int> count(-1, kMaxSmoothnessNeighbours);
  int finite = 0, infinite = 0;
  for (int trial = 0; trial < 400; ++trial) {
    GapBatch batch;
    for (auto* plane : {&batch.left, &batch.right}) {
      for (auto& row : *plane) {
        // Entries beyond a lane's count hold junk, NaN included: they must not count.
        for (auto& v : row) v = trial % 3 == 0 ? std::numeric_limits<float>::quiet_NaN() : gap(rng) * 100.0f;
      }
    }
    GapCounts left{}, right{};
    for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
      left[lane] = count(rng);
      right[lane] = trial % 5 == 0 ? left[lane] : count(rng);
      for (int k = 0; k < left[lane]; ++k) batch.left[static_cast<std::size_t>(k)][lane] = gap(rng);
      for (int k = 0; k < right[lane]; ++k) batch.right[static_cast<std::size_t>(k)][lane] = gap(rng);
    }
    AngleSums s_d{};
    side_deviations_counted(batch, left, right, s_d);
    for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
      const float want = std::sqrt(std::min(test::gap_variance(batch.left, lane, left[lane]), test::gap_variance(batch.right, lane, right[lane])));
      ASSERT_EQ(bits(s_d[lane]), bits(want)) << "trial " << trial << " lane " << lane << ": " << left[lane] << " / "
                                             << right[lane] << " gaps, " << s_d[lane] << " vs " << want;
      (std::isinf(want) ? infinite : finite) += 1;
    }
  }
  EXPECT_GT(finite, 100);   // most lanes have a side with two gaps or more
  EXPECT_GT(infinite, 10);  // and some have none
}

TEST(RoadSideDeviations, EqualGapsHaveNoDeviation) {
  GapBatch batch{};
  GapCounts left{}, right{};
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
    left[lane] = 9;
    right[lane] = static_cast<int>(lane);  // 0 .. 7 gaps: below two the right side does not count
    for (std::size_t k = 0; k < 9; ++k) batch.left[k][lane] = 0.25f;  // exact in binary, so the mean is too
    for (std::size_t k = 0; k < lane; ++k) batch.right[k][lane] = 0.01f * static_cast<float>(k + 1);
  }
  AngleSums s_d{};
  side_deviations_counted(batch, left, right, s_d);
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) EXPECT_EQ(s_d[lane], 0.0f) << lane;
}

}  // namespace
}  // namespace drivable::pipeline
