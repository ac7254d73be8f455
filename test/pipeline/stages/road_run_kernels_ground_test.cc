// The ground-test kernels of road_kernels_ground.h against the one-pixel formulas of road_candidates.h, written
// here per lane (Eq. 8: an obstacle neighbour within kEq8ReachM blocks; the slope to a ground neighbour above /
// below must stay within slope * horizontal distance + tolerance): random labels and points that straddle both
// limits, with and without the rows above and below, for the portable, SSE2, AVX2 and dispatching kernels.
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/road_candidates.h"
#include "pipeline/stages/road_kernels_ground.h"
#include "pipeline/stages/smoothness_angles.h"

namespace drivable::pipeline {
namespace {

constexpr auto kGround = static_cast<uint8_t>(PointLabel::kGround);
constexpr auto kObstacle = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr auto kNone = static_cast<uint8_t>(PointLabel::kNone);
constexpr std::ptrdiff_t kCols = 12;  // three rows of 12 pixels; the run is columns 2 .. 9 of the middle row

struct Patch {
  std::vector<float> x, y, z;
  std::vector<uint8_t> label;
  explicit Patch(unsigned seed, float obstacle_share) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f), step(-0.25f, 0.25f);
    for (std::ptrdiff_t i = 0; i < 3 * kCols; ++i) {
      const float row = static_cast<float>(i / kCols);
      // Rows about 0.2 m apart, heights that make some steps steeper than 15 degrees and some obstacles nearer
      // than 0.3 m.
      x.push_back(5.0f + 0.2f * row + step(rng) * 0.8f);
      y.push_back(0.1f * static_cast<float>(i % kCols) + step(rng) * 0.2f);
      z.push_back(step(rng) * 0.4f);
      const float p = u(rng);
      label.push_back(p < obstacle_share ? kObstacle : (p < 0.9f ? kGround : kNone));
    }
  }
  [[nodiscard]] GroundTestRun run(bool up, bool down) const {
    const std::ptrdiff_t i0 = kCols + 2;
    GroundTestRun r;
    r.x = x.data() + i0;
    r.y = y.data() + i0;
    r.z = z.data() + i0;
    r.label = label.data() + i0;
    r.row_stride = kCols;
    r.has_up = up;
    r.has_down = down;
    r.slope = std::tan(15.0f * 3.14159265f / 180.0f);
    r.tolerance_m = 0.02f;
    return r;
  }
};

// The one-pixel tests for lane `lane` of `r`.
bool passes(const GroundTestRun& r, std::ptrdiff_t lane) {
  const auto near = [&](std::ptrdiff_t off) {
    const float dx = r.x[lane] - r.x[lane + off], dy = r.y[lane] - r.y[lane + off], dz = r.z[lane] - r.z[lane + off];
    return dx * dx + dy * dy + dz * dz <= kEq8ReachM * kEq8ReachM;
  };
  const auto steep = [&](std::ptrdiff_t off) {
    const float dx = r.x[lane] - r.x[lane + off], dy = r.y[lane] - r.y[lane + off];
    return std::fabs(r.z[lane] - r.z[lane + off]) > r.slope * std::sqrt(dx * dx + dy * dy) + r.tolerance_m;
  };
  const std::ptrdiff_t s = r.row_stride;
  const auto blocks = [&](std::ptrdiff_t off) { return r.label[lane + off] == kObstacle && near(off); };
  if (blocks(-1) || blocks(1) || (r.has_up && blocks(s)) || (r.has_down && blocks(-s))) return false;
  return !((r.has_up && r.label[lane + s] == kGround && steep(s)) ||
           (r.has_down && r.label[lane - s] == kGround && steep(-s)));
}

TEST(RoadRunKernelsGround, EveryKernelGivesTheOnePixelDecisions) {
  int passed = 0, failed = 0;
  for (unsigned seed = 0; seed < 400; ++seed) {
    const Patch patch(seed, seed % 4 == 0 ? 0.0f : 0.25f);
    for (int rows = 0; rows < 4; ++rows) {
      const GroundTestRun r = patch.run((rows & 1) != 0, (rows & 2) != 0);
      unsigned want = 0;
      for (std::ptrdiff_t lane = 0; lane < 8; ++lane) want |= passes(r, lane) ? 1u << lane : 0u;
      ASSERT_EQ(run_ground_tests_portable(r), want) << "seed " << seed;
      ASSERT_EQ(run_ground_tests_sse2(r), want) << "seed " << seed;
      if (avx2_available()) {
        ASSERT_EQ(run_ground_tests_avx2(r), want) << "seed " << seed;
      }
      ASSERT_EQ(run_ground_tests(r), want) << "seed " << seed;
      for (std::ptrdiff_t lane = 0; lane < 8; ++lane) {
        if (((want >> lane) & 1u) != 0) {
          ++passed;
        } else {
          ++failed;
        }
      }
    }
  }
  // Both outcomes occur often: the random patches straddle the limits.
  EXPECT_GT(passed, 1000);
  EXPECT_GT(failed, 1000);
  if (!avx2_available()) GTEST_SKIP() << "no AVX2 on this processor: the AVX2 kernel was not compared";
}

}  // namespace
}  // namespace drivable::pipeline
