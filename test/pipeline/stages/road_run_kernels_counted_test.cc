// side_deviations_counted's kernels (smoothness_angles.h): SSE2, AVX2 and the dispatching entry point give, bit for
// bit, the one-pixel s_d of Eq. 9 written here per lane (population variance of each side's gaps, summed in order; a
// side with fewer than two gaps counts as +inf; the square root of the smaller), for random gap counts 0..32 per
// side and lane and entries beyond a lane's count that hold garbage.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>

#include "pipeline/stages/smoothness_angles.h"
#include "test/support/gap_variance_reference.h"

namespace drivable::pipeline {
namespace {

TEST(RoadRunKernelsCounted, EveryKernelGivesTheOnePixelDeviation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> gap(0.01f, 0.05f), garbage(-1e6f, 1e6f);
  std::uniform_int_distribution<int> count(0, kMaxSmoothnessNeighbours);
  int finite = 0, infinite = 0;
  for (int trial = 0; trial < 300; ++trial) {
    GapBatch batch{};
    GapCounts left{}, right{};
    for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
      left[lane] = count(rng) % (trial % 3 == 0 ? 3 : kMaxSmoothnessNeighbours + 1);  // some lanes with 0-2 gaps
      right[lane] = count(rng);
      for (std::size_t k = 0; k < static_cast<std::size_t>(kMaxSmoothnessNeighbours); ++k) {
        batch.left[k][lane] = static_cast<int>(k) < left[lane] ? gap(rng) : garbage(rng);
        batch.right[k][lane] = static_cast<int>(k) < right[lane] ? gap(rng) : garbage(rng);
      }
    }
    AngleSums sse2{}, avx2{}, any{};
    side_deviations_counted_sse2(batch, left, right, sse2);
    side_deviations_counted(batch, left, right, any);
    if (avx2_available()) side_deviations_counted_avx2(batch, left, right, avx2);
    for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
      const float want = std::sqrt(std::min(test::gap_variance(batch.left, lane, left[lane]),
                                            test::gap_variance(batch.right, lane, right[lane])));
      ASSERT_EQ(std::bit_cast<uint32_t>(sse2[lane]), std::bit_cast<uint32_t>(want)) << "trial " << trial;
      ASSERT_EQ(std::bit_cast<uint32_t>(any[lane]), std::bit_cast<uint32_t>(want)) << "trial " << trial;
      if (avx2_available()) {
        ASSERT_EQ(std::bit_cast<uint32_t>(avx2[lane]), std::bit_cast<uint32_t>(want)) << "trial " << trial;
      }
      if (std::isinf(want)) {
        ++infinite;
      } else {
        ++finite;
      }
    }
  }
  // Both kinds of lanes occur: sides with enough gaps and lanes where neither side has two.
  EXPECT_GT(finite, 1000);
  EXPECT_GT(infinite, 20);
  if (!avx2_available()) GTEST_SKIP() << "no AVX2 on this processor: the AVX2 kernel was not compared";
}

}  // namespace
}  // namespace drivable::pipeline
