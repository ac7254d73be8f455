// fit_ground_plane bins its candidates four points at a time: the lowest return it keeps per polar bin (left in its
// bin_best scratch) must be the one the scalar rule of mount_estimator.h gives (azimuth_bin of polar.h, 1-metre
// rings from min_distance_m), also on the axes, at -0, on sector and band borders and for points without a return.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/mount_estimator.h"
#include "pipeline/stages/polar.h"

namespace drivable::pipeline {
namespace {

TEST(GroundPlaneBins, LowestReturnPerBinEqualsTheScalarRule) {
  const PlaneFitParams params;
  std::vector<float> x, y, z, range;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const auto add = [&](float px, float py, float r) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(-1.7f + 0.3f * u(rng));
    range.push_back(r);
  };
  // Axes and diagonals (both signs, -0), the band edges, and sector borders (every 10 degrees).
  for (float d : {1.4999f, 1.5f, 1.5001f, 2.0f, 7.0f, 29.999f, 30.0f, 30.001f}) {
    for (float sx : {1.0f, -1.0f}) {
      add(sx * d, 0.0f, 1.0f);
      add(sx * d, -0.0f, 1.0f);
      add(0.0f, sx * d, 1.0f);
      add(-0.0f, sx * d, 1.0f);
      add(sx * d * 0.70710678f, d * 0.70710678f, 1.0f);
    }
  }
  for (int k = 0; k < 36; ++k) {
    const float a = static_cast<float>(k) * 10.0f * 3.14159265f / 180.0f;
    add(10.0f * std::cos(a), 10.0f * std::sin(a), 1.0f);
  }
  add(5.0f, 5.0f, 0.0f);  // no return: never a candidate, however low
  z.back() = -100.0f;
  // Random points around the band, some without a return; 30 001 in all so that the scalar tail runs too.
  while (x.size() < 30001) add(35.0f * u(rng), 35.0f * u(rng), u(rng) < 0.1f ? 0.0f : 1.0f);
  const PointsView points{x, y, z, range};

  std::array<int32_t, kPlaneBins> got{};
  (void)fit_ground_plane(points, params, got);

  std::array<int32_t, kPlaneBins> want{};
  want.fill(-1);
  const float ring_m = (params.max_distance_m - params.min_distance_m) / static_cast<float>(kPlaneRings);
  const float min2 = params.min_distance_m * params.min_distance_m;
  const float max2 = params.max_distance_m * params.max_distance_m;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(range[i] > 0.0f)) continue;
    const float r2 = x[i] * x[i] + y[i] * y[i];
    if (r2 < min2 || r2 >= max2) continue;
    const int sector = azimuth_bin(y[i], x[i], kPlaneSectors);
    const int ring = std::min(kPlaneRings - 1, static_cast<int>((std::sqrt(r2) - params.min_distance_m) / ring_m));
    auto& best = want[static_cast<std::size_t>(sector * kPlaneRings + ring)];
    if (best < 0 || z[i] < z[static_cast<std::size_t>(best)]) best = static_cast<int32_t>(i);
  }
  int filled = 0;
  for (std::size_t b = 0; b < want.size(); ++b) {
    ASSERT_EQ(got[b], want[b]) << "bin " << b;
    filled += want[b] >= 0;
  }
  EXPECT_GT(filled, kPlaneBins * 9 / 10);
}

}  // namespace
}  // namespace drivable::pipeline
