// The run kernels of smoothness_angles.h, which read eight consecutive pixels' neighbours in place: bit for bit the
// batch kernels applied to batches filled with the same offset differences / gaps (the path road_candidates took
// before them), for strides 1-3, every pair count, and SSE2, AVX2 and the dispatching entry point alike.
#include <gtest/gtest.h>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "pipeline/stages/smoothness_angles.h"

namespace drivable::pipeline {
namespace {

constexpr int kMaxStride = 3;
// Room on both sides of the eight pixels for the farthest pair at the largest stride.
constexpr std::ptrdiff_t kMargin = kMaxStride * kMaxSmoothnessNeighbours;

// One beam of flat, noisy ground (mostly nearly collinear neighbours), with some repeated points (zero vectors).
struct Beam {
  std::vector<float> x, y, z;
  explicit Beam(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> noise(-0.01f, 0.01f), u(0.0f, 1.0f);
    const std::size_t n = 8 + 2 * static_cast<std::size_t>(kMargin);
    for (std::size_t i = 0; i < n; ++i) {
      const bool repeat = i > 0 && u(rng) < 0.05f;
      x.push_back(repeat ? x.back() : 5.0f + noise(rng));
      y.push_back(repeat ? y.back() : 0.03f * static_cast<float>(i) + noise(rng));
      z.push_back(repeat ? z.back() : (u(rng) < 0.1f ? 0.2f : 0.0f) + noise(rng));
    }
  }
  [[nodiscard]] RunCoordinates centre() const { return {x.data() + kMargin, y.data() + kMargin, z.data() + kMargin}; }
};

// The batch push_run used to fill: pair n of lane l is v[l -+ step (n + 1)] - v[l].
AngleBatch offset_batch(const RunCoordinates& v, int step, int pairs) {
  AngleBatch b{};
  for (int k = 0; k < pairs; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(step) * (k + 1);
    for (std::ptrdiff_t lane = 0; lane < kAngleLanes; ++lane) {
      const auto ul = static_cast<std::size_t>(lane);
      b.ax[uk][ul] = v.x[lane - off] - v.x[lane];
      b.ay[uk][ul] = v.y[lane - off] - v.y[lane];
      b.az[uk][ul] = v.z[lane - off] - v.z[lane];
      b.bx[uk][ul] = v.x[lane + off] - v.x[lane];
      b.by[uk][ul] = v.y[lane + off] - v.y[lane];
      b.bz[uk][ul] = v.z[lane + off] - v.z[lane];
    }
  }
  return b;
}

void expect_bit_equal(const AngleSums& expected, const AngleSums& actual, const char* what, int step, int pairs) {
  for (std::size_t lane = 0; lane < expected.size(); ++lane) {
    ASSERT_EQ(std::bit_cast<uint32_t>(expected[lane]), std::bit_cast<uint32_t>(actual[lane]))
        << what << " step " << step << " pairs " << pairs << " lane " << lane;
  }
}

TEST(RoadRunKernels, AnglesFromTheCoordinatesEqualTheBatchKernel) {
  int nonzero = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Beam beam(seed);
    const RunCoordinates v = beam.centre();
    for (int step = 1; step <= kMaxStride; ++step) {
      for (int pairs = 0; pairs <= kMaxSmoothnessNeighbours; ++pairs) {
        AngleSums expected{}, sse2{}, any{};
        angle_sums_scalar(offset_batch(v, step, pairs), pairs, expected);
        run_angle_sums_sse2(v, step, pairs, sse2);
        expect_bit_equal(expected, sse2, "sse2", step, pairs);
        run_angle_sums(v, step, pairs, any);
        expect_bit_equal(expected, any, "dispatch", step, pairs);
        if (avx2_available()) {
          AngleSums avx2{};
          run_angle_sums_avx2(v, step, pairs, avx2);
          expect_bit_equal(expected, avx2, "avx2", step, pairs);
        }
        for (float s : expected) nonzero += s > 0.0f ? 1 : 0;
      }
    }
  }
  EXPECT_GT(nonzero, 1000);  // the sums compared are real angle sums, not zeros
  if (!avx2_available()) GTEST_SKIP() << "no AVX2 on this processor: the AVX2 run kernel was not compared";
}

TEST(RoadRunKernels, AngleDecisionsAreThoseOfTheOnePixelFormula) {
  int accepted = 0, rejected = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const Beam beam(seed);
    const RunCoordinates v = beam.centre();
    for (int step = 1; step <= kMaxStride; ++step) {
      for (int pairs = 1; pairs <= kMaxSmoothnessNeighbours; ++pairs) {
        for (float threshold : {0.3f, 0.75f, 1.2f}) {
          AngleSums sums{};
          angle_sums_scalar(offset_batch(v, step, pairs), pairs, sums);
          unsigned expected = 0;
          for (std::size_t lane = 0; lane < sums.size(); ++lane) {
            // s_a = pi - mean angle (road_candidates.h), compared with S_ath.
            if (std::numbers::pi_v<float> - sums[lane] / static_cast<float>(pairs) < threshold) expected |= 1u << lane;
          }
          EXPECT_EQ(run_angle_candidates_sse2(v, step, pairs, threshold), expected) << step << " " << pairs;
          EXPECT_EQ(run_angle_candidates(v, step, pairs, threshold), expected) << step << " " << pairs;
          if (avx2_available()) {
            EXPECT_EQ(run_angle_candidates_avx2(v, step, pairs, threshold), expected) << step << " " << pairs;
          }
          accepted += std::popcount(expected);
          rejected += 8 - std::popcount(expected);
        }
      }
    }
  }
  // Both decisions occur.
  EXPECT_GT(accepted, 200);
  EXPECT_GT(rejected, 200);
}

TEST(RoadRunKernels, SideDeviationsReadInPlaceEqualTheBatchKernel) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> gap(0.01f, 0.05f);
  const std::size_t n = 8 + 2 * static_cast<std::size_t>(kMargin);
  std::vector<float> prev(n), next(n);
  int distinct = 0;
  for (int trial = 0; trial < 20; ++trial) {
    for (std::size_t i = 0; i < n; ++i) {
      prev[i] = gap(rng);
      next[i] = trial % 4 == 0 ? 0.03f : gap(rng);  // equal gaps: s_d exactly 0 on that side
    }
    const float* left = prev.data() + kMargin;
    const float* right = next.data() + kMargin;
    for (int step = 1; step <= kMaxStride; ++step) {
      for (int gaps = 2; gaps < kMaxSmoothnessNeighbours; ++gaps) {
        GapBatch batch{};
        for (int k = 0; k < gaps; ++k) {
          const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(step) * (k + 1);
          for (std::ptrdiff_t lane = 0; lane < kAngleLanes; ++lane) {
            batch.left[static_cast<std::size_t>(k)][static_cast<std::size_t>(lane)] = left[lane - off];
            batch.right[static_cast<std::size_t>(k)][static_cast<std::size_t>(lane)] = right[lane + off];
          }
        }
        AngleSums expected{}, sse2{}, any{};
        side_deviations(batch, gaps, expected);
        run_side_deviations_sse2(left, right, step, gaps, sse2);
        expect_bit_equal(expected, sse2, "sse2", step, gaps);
        run_side_deviations(left, right, step, gaps, any);
        expect_bit_equal(expected, any, "dispatch", step, gaps);
        if (avx2_available()) {
          AngleSums avx2{};
          run_side_deviations_avx2(left, right, step, gaps, avx2);
          expect_bit_equal(expected, avx2, "avx2", step, gaps);
        }
        distinct += expected[0] != expected[1] ? 1 : 0;
      }
    }
  }
  EXPECT_GT(distinct, 100);  // lanes differ: each lane reads its own gaps
}

}  // namespace
}  // namespace drivable::pipeline
