// The lane-parallel Eq. 9 kernels (smoothness_angles.h): the scalar, SSE2 and AVX2 kernels agree bit for bit, the
// angle sums match acos in double precision, and the side deviations match the one-pixel formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <random>

#include "pipeline/stages/smoothness_angles.h"

namespace drivable::pipeline {
namespace {

// Random pair vectors: mostly nearly opposite (flat ground), some arbitrary, some zero.
AngleBatch random_batch(std::mt19937& rng, int pairs) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> kind(0, 9);
  AngleBatch b{};
  for (int k = 0; k < pairs; ++k) {
    for (int lane = 0; lane < kAngleLanes; ++lane) {
      const auto uk = static_cast<std::size_t>(k), ul = static_cast<std::size_t>(lane);
      const int what = kind(rng);
      const float ax = u(rng), ay = u(rng), az = 0.05f * u(rng);
      b.ax[uk][ul] = ax;
      b.ay[uk][ul] = ay;
      b.az[uk][ul] = az;
      if (what < 6) {  // nearly collinear through the centre
        b.bx[uk][ul] = -1.3f * ax + 0.01f * u(rng);
        b.by[uk][ul] = -1.3f * ay + 0.01f * u(rng);
        b.bz[uk][ul] = -az + 0.01f * u(rng);
      } else if (what < 9) {
        b.bx[uk][ul] = u(rng);
        b.by[uk][ul] = u(rng);
        b.bz[uk][ul] = u(rng);
      } else {  // a zero vector: cosine 1, angle 0
        b.bx[uk][ul] = b.by[uk][ul] = b.bz[uk][ul] = 0.0f;
      }
    }
  }
  return b;
}

double reference_angle(const AngleBatch& b, std::size_t k, std::size_t lane) {
  const double ax = b.ax[k][lane], ay = b.ay[k][lane], az = b.az[k][lane];
  const double bx = b.bx[k][lane], by = b.by[k][lane], bz = b.bz[k][lane];
  const double norms = std::sqrt((ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz));
  if (norms == 0.0) return 0.0;
  return std::acos(std::clamp((ax * bx + ay * by + az * bz) / norms, -1.0, 1.0));
}

TEST(RoadSmoothnessKernels, ScalarSse2AndAvx2AgreeBitForBit) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const int pairs = trial % (kMaxSmoothnessNeighbours + 1);
    const AngleBatch b = random_batch(rng, pairs);
    AngleSums scalar{}, sse2{}, avx2{};
    angle_sums_scalar(b, pairs, scalar);
    angle_sums_sse2(b, pairs, sse2);
    for (std::size_t lane = 0; lane < scalar.size(); ++lane) {
      ASSERT_EQ(std::bit_cast<uint32_t>(scalar[lane]), std::bit_cast<uint32_t>(sse2[lane])) << trial << " " << lane;
    }
    if (avx2_available()) {
      angle_sums_avx2(b, pairs, avx2);
      for (std::size_t lane = 0; lane < scalar.size(); ++lane) {
        ASSERT_EQ(std::bit_cast<uint32_t>(scalar[lane]), std::bit_cast<uint32_t>(avx2[lane])) << trial << " " << lane;
      }
    }
  }
  if (!avx2_available()) GTEST_SKIP() << "no AVX2 on this processor: only scalar and SSE2 were compared";
}

TEST(RoadSmoothnessKernels, AngleSumsMatchAcos) {
  std::mt19937 rng(11);
  for (int pairs : {1, 3, 10, kMaxSmoothnessNeighbours}) {
    const AngleBatch b = random_batch(rng, pairs);
    AngleSums sums{};
    angle_sums(b, pairs, sums);
    for (std::size_t lane = 0; lane < sums.size(); ++lane) {
      double expected = 0.0;
      for (int k = 0; k < pairs; ++k) expected += reference_angle(b, static_cast<std::size_t>(k), lane);
      // A & S 4.4.45 is within 7e-5 rad per angle; float sums add a little.
      EXPECT_NEAR(sums[lane], expected, 1e-4 * pairs + 1e-5) << pairs << " " << lane;
    }
  }
  // Pairs past `pairs` are ignored even when they hold vectors.
  const AngleBatch b = random_batch(rng, 10);
  AngleSums none{};
  angle_sums(b, 0, none);
  for (float s : none) EXPECT_EQ(s, 0.0f);
}

TEST(RoadSmoothnessKernels, SideDeviationsFollowTheOnePixelFormula) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> gap(0.01f, 0.2f);
  for (int gaps : {2, 5, 9, kMaxSmoothnessNeighbours}) {
    GapBatch b{};
    for (int k = 0; k < gaps; ++k) {
      for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
        b.left[static_cast<std::size_t>(k)][lane] = gap(rng);
        b.right[static_cast<std::size_t>(k)][lane] = lane == 3 ? 0.05f : gap(rng);  // lane 3: one even side
      }
    }
    AngleSums s_d{};
    side_deviations(b, gaps, s_d);
    for (std::size_t lane = 0; lane < s_d.size(); ++lane) {
      // The population variance of each side in the order of road_candidates.cc's gap_variance.
      const auto variance = [&](const AngleBatch::Plane& side) {
        float sum = 0.0f;
        for (int k = 0; k < gaps; ++k) sum += side[static_cast<std::size_t>(k)][lane];
        const float mean = sum / static_cast<float>(gaps);
        float acc = 0.0f;
        for (int k = 0; k < gaps; ++k) {
          const float d = side[static_cast<std::size_t>(k)][lane] - mean;
          acc += d * d;
        }
        return acc / static_cast<float>(gaps);
      };
      const float expected = std::sqrt(std::min(variance(b.left), variance(b.right)));
      EXPECT_EQ(std::bit_cast<uint32_t>(s_d[lane]), std::bit_cast<uint32_t>(expected)) << gaps << " " << lane;
    }
    EXPECT_LT(s_d[3], 1e-6f);  // equal gaps on the right: no spread (up to rounding of the mean)
  }
}

}  // namespace
}  // namespace drivable::pipeline
