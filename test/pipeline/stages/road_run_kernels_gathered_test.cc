// gathered_angle_sums (smoothness_angles.h): the angle sums of pixels given by indices, bit for bit those of the
// batch kernel on the AngleBatch the indices describe (the path the one-pixel queue of road_candidates took before:
// vectors v[left] - v[centre], v[right] - v[centre] per pair, zero vectors past a lane's pair count), for random
// pair counts 0..32 per lane, SSE2, AVX2 and the dispatching entry point. Indices past a lane's count point far
// outside the points: a kernel that read them would fault.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/smoothness_angles.h"

namespace drivable::pipeline {
namespace {

TEST(RoadRunKernelsGathered, EqualTheBatchKernelOnTheFilledBatch) {
  std::mt19937 rng(5);
  constexpr int kPoints = 4000;
  std::uniform_real_distribution<float> coord(-20.0f, 20.0f), u(0.0f, 1.0f);
  std::uniform_int_distribution<int32_t> index(0, kPoints - 1);
  std::uniform_int_distribution<int> count(0, kMaxSmoothnessNeighbours);
  std::vector<float> x(kPoints), y(kPoints), z(kPoints);
  for (int i = 0; i < kPoints; ++i) {
    x[static_cast<std::size_t>(i)] = coord(rng);
    y[static_cast<std::size_t>(i)] = coord(rng);
    z[static_cast<std::size_t>(i)] = 0.05f * coord(rng);
  }
  const RunCoordinates v{x.data(), y.data(), z.data()};
  int distinct = 0;
  for (int trial = 0; trial < 300; ++trial) {
    IndexBatch indices{};
    AngleBatch filled{};
    int most = 0;
    for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
      const int pairs = trial % 5 == 0 && lane % 2 == 1 ? 0 : count(rng);
      indices.pairs[lane] = pairs;
      most = std::max(most, pairs);
      const int32_t c = index(rng);
      indices.centre[lane] = c;
      for (int k = 0; k < kMaxSmoothnessNeighbours; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        // Sometimes the pixel itself (a zero vector, cosine 1).
        const int32_t l = u(rng) < 0.05f ? c : index(rng), r = index(rng);
        indices.left[uk][lane] = k < pairs ? l : (1 << 30);
        indices.right[uk][lane] = k < pairs ? r : -(1 << 30);
        if (k < pairs) {
          const auto ul = static_cast<std::size_t>(l), ur = static_cast<std::size_t>(r), uc = static_cast<std::size_t>(c);
          filled.ax[uk][lane] = x[ul] - x[uc];
          filled.ay[uk][lane] = y[ul] - y[uc];
          filled.az[uk][lane] = z[ul] - z[uc];
          filled.bx[uk][lane] = x[ur] - x[uc];
          filled.by[uk][lane] = y[ur] - y[uc];
          filled.bz[uk][lane] = z[ur] - z[uc];
        }
      }
    }
    AngleSums want{}, sse2{}, any{};
    angle_sums_scalar(filled, most, want);
    gathered_angle_sums_sse2(v, indices, most, sse2);
    gathered_angle_sums(v, indices, most, any);
    for (std::size_t lane = 0; lane < want.size(); ++lane) {
      ASSERT_EQ(std::bit_cast<uint32_t>(sse2[lane]), std::bit_cast<uint32_t>(want[lane])) << "trial " << trial;
      ASSERT_EQ(std::bit_cast<uint32_t>(any[lane]), std::bit_cast<uint32_t>(want[lane])) << "trial " << trial;
    }
    if (avx2_available()) {
      AngleSums avx2{};
      gathered_angle_sums_avx2(v, indices, most, avx2);
      for (std::size_t lane = 0; lane < want.size(); ++lane) {
        ASSERT_EQ(std::bit_cast<uint32_t>(avx2[lane]), std::bit_cast<uint32_t>(want[lane])) << "trial " << trial;
      }
    }
    distinct += want[0] != want[1] ? 1 : 0;
  }
  EXPECT_GT(distinct, 200);  // lanes differ: each reads its own points
  if (!avx2_available()) GTEST_SKIP() << "no AVX2 on this processor: the AVX2 kernel was not compared";
}

}  // namespace
}  // namespace drivable::pipeline
