// The per-ring kernels of E20 (pipeline/stages/vegetation_ring.h) against one-return loops written from the
// header's contracts, on random rings with gaps (no return, NaN range, outside the map) and lengths that are not
// multiples of the vector width; values near the thresholds so that both outcomes occur.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/vegetation_ring.h"

namespace drivable::pipeline {
namespace {

struct Row {
  std::vector<float> range, z;
  std::vector<int32_t> cell;
};

// `cols` columns of ground returns around z = 0 with grass-like jumps; `gap_rate` of the columns without a return
// in the map (a third each: range 0, NaN range, cell -1), in runs so that whole vector blocks are empty too.
Row random_row(int cols, float gap_rate, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Row r;
  bool gap = false;
  for (int c = 0; c < cols; ++c) {
    if (u(rng) < 0.1f) gap = u(rng) < gap_rate;
    const float kind = u(rng);
    float range = 2.0f + 30.0f * u(rng);
    int32_t cell = static_cast<int32_t>(u(rng) * 1000.0f);
    if (gap) {
      if (kind < 0.33f) range = 0.0f;
      else if (kind < 0.66f) range = std::numeric_limits<float>::quiet_NaN();
      else cell = -1;
    }
    r.range.push_back(range);
    r.cell.push_back(cell);
    r.z.push_back(u(rng) < 0.5f ? 0.005f * u(rng) : 0.04f * u(rng) - 0.02f);
  }
  return r;
}

TEST(VegetationRing, GatherKeepsExactlyTheReturnsInTheMapInColumnOrder) {
  int kept_total = 0, dropped_total = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const int cols = 1 + static_cast<int>(seed * 37 % 301);
    const Row row = random_row(cols, 0.05f * static_cast<float>(seed % 20), seed);
    const int32_t first = 1000 * static_cast<int32_t>(seed);
    std::vector<int32_t> pixel(static_cast<std::size_t>(cols), -7);
    std::vector<float> z(static_cast<std::size_t>(cols)), range(static_cast<std::size_t>(cols));
    const int n = gather_ring(row.range.data(), row.z.data(), row.cell.data(), cols, first, pixel.data(), z.data(),
                              range.data());
    std::vector<int32_t> want;
    for (int c = 0; c < cols; ++c) {
      const auto i = static_cast<std::size_t>(c);
      if (row.range[i] > 0.0f && row.cell[i] >= 0) want.push_back(first + c);
    }
    ASSERT_EQ(n, static_cast<int>(want.size())) << "seed " << seed;
    for (int k = 0; k < n; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      ASSERT_EQ(pixel[kk], want[kk]) << "seed " << seed << " return " << k;
      const auto col = static_cast<std::size_t>(want[kk] - first);
      EXPECT_EQ(z[kk], row.z[col]);
      EXPECT_EQ(range[kk], row.range[col]);
    }
    kept_total += n;
    dropped_total += cols - n;
  }
  EXPECT_GT(kept_total, 1000);
  EXPECT_GT(dropped_total, 500);
}

TEST(VegetationRing, FindJumpsListsTheReturnsTheOneReturnTestFlags) {
  const JumpTest test{0.015f, 0.03f, 1.8f};
  int jumps_total = 0, returns_total = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const int n = static_cast<int>(seed * 53 % 211);
    Row row = random_row(n, 0.0f, seed);
    // Some returns high above the sensor or steep below it: the noise term is 0 there, large here.
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (auto& z : row.z) {
      if (u(rng) < 0.05f) z = 2.5f;
      if (u(rng) < 0.05f) z = -1.0f;
    }
    std::vector<int32_t> jump_at(static_cast<std::size_t>(std::max(n, 1)), -1);
    const int count = find_jumps(row.z.data(), row.range.data(), n, test, jump_at.data());
    std::vector<int32_t> want;
    for (int k = 1; k + 1 < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (test.jumps(row.z[i - 1], row.z[i], row.z[i + 1], row.range[i])) want.push_back(k);
    }
    ASSERT_EQ(count, static_cast<int>(want.size())) << "seed " << seed;
    for (int j = 0; j < count; ++j) EXPECT_EQ(jump_at[static_cast<std::size_t>(j)], want[static_cast<std::size_t>(j)]);
    jumps_total += count;
    returns_total += std::max(n - 2, 0);
  }
  EXPECT_GT(jumps_total, 100);
  EXPECT_LT(jumps_total, returns_total);
}

// The AVX2 forms (where this CPU runs them) give what the SSE2 forms give, on rows long enough for both widths.
TEST(VegetationRing, TheSse2AndTheDispatchedFormsAgree) {
  if (!ring_kernels_use_avx2()) GTEST_SKIP() << "no AVX2 on this CPU: gather_ring and find_jumps are the SSE2 forms";
  const JumpTest test{0.015f, 0.03f, 1.8f};
  int jumps_total = 0;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    const int cols = 3 + static_cast<int>(seed * 41 % 517);
    const Row row = random_row(cols, 0.03f * static_cast<float>(seed % 25), seed);
    const auto size = static_cast<std::size_t>(cols);
    std::vector<int32_t> pixel_a(size), pixel_b(size), jumps_a(size), jumps_b(size);
    std::vector<float> z_a(size), z_b(size), range_a(size), range_b(size);
    const int n_a = gather_ring(row.range.data(), row.z.data(), row.cell.data(), cols, 7, pixel_a.data(), z_a.data(),
                                range_a.data());
    const int n_b = gather_ring_sse2(row.range.data(), row.z.data(), row.cell.data(), cols, 7, pixel_b.data(),
                                     z_b.data(), range_b.data());
    ASSERT_EQ(n_a, n_b) << "seed " << seed;
    for (int k = 0; k < n_a; ++k) ASSERT_EQ(pixel_a[static_cast<std::size_t>(k)], pixel_b[static_cast<std::size_t>(k)]);
    const int j_a = find_jumps(z_a.data(), range_a.data(), n_a, test, jumps_a.data());
    const int j_b = find_jumps_sse2(z_a.data(), range_a.data(), n_a, test, jumps_b.data());
    ASSERT_EQ(j_a, j_b) << "seed " << seed;
    for (int j = 0; j < j_a; ++j) EXPECT_EQ(jumps_a[static_cast<std::size_t>(j)], jumps_b[static_cast<std::size_t>(j)]);
    jumps_total += j_a;
  }
  EXPECT_GT(jumps_total, 100);
}

TEST(VegetationRing, TheJumpTestGrowsWithTheDepressionOfTheReturn) {
  const JumpTest test{0.015f, 0.03f, 1.8f};
  // 2 cm above the mean of its neighbours: a jump seen at a grazing angle (1.8 m below the sensor, 30 m out)...
  EXPECT_TRUE(test.jumps(0.0f, 0.02f, 0.0f, 30.0f));
  // ...but not seen steeply (1.8 m below, 2 m out: the noise term is 3 x 1 cm x 0.9 = 2.7 cm).
  EXPECT_FALSE(test.jumps(0.0f, 0.02f, 0.0f, 2.0f));
  EXPECT_FALSE(test.jumps(0.0f, 0.01f, 0.0f, 30.0f));
}

TEST(VegetationRing, LinksMatchTheOneReturnFormula) {
  const LinkLimits limits{0.3f, 3.0f, 0.5f};
  int linked_total = 0, links_total = 0;
  for (unsigned seed = 1; seed <= 30; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const int n = static_cast<int>(seed * 29 % 157) + 1;
    std::vector<float> x, y, z;
    float azimuth = 0.0f;
    for (int k = 0; k < n; ++k) {
      // A ring ~10 m out with steps of 0-0.5 m along it, radial jumps (a pole before the field) and height steps;
      // a few returns at the sensor (rho below 0.1 m).
      azimuth += 0.04f * u(rng);
      const float rho = u(rng) < 0.03f ? 0.05f * u(rng) : (u(rng) < 0.1f ? 6.0f : 10.0f) + 0.2f * u(rng);
      x.push_back(rho * std::cos(azimuth));
      y.push_back(rho * std::sin(azimuth));
      z.push_back(u(rng) < 0.1f ? 0.8f * u(rng) : 0.02f * u(rng));
    }
    std::vector<float> rho(static_cast<std::size_t>(n)), along(static_cast<std::size_t>(n));
    std::vector<uint8_t> linked(static_cast<std::size_t>(n), 9);
    ring_links(x.data(), y.data(), z.data(), n, limits, rho.data(), along.data(), linked.data());
    for (int k = 1; k < n; ++k) {
      const auto i = static_cast<std::size_t>(k);
      const float a_rho = std::sqrt(x[i - 1] * x[i - 1] + y[i - 1] * y[i - 1]);
      const float b_rho = std::sqrt(x[i] * x[i] + y[i] * y[i]);
      const float want_along = std::abs(x[i - 1] * y[i] - y[i - 1] * x[i]) / std::max(b_rho, 0.1f);
      const bool want_linked = want_along <= limits.max_gap_m && std::abs(b_rho - a_rho) <= limits.max_radial_m &&
                               std::abs(z[i] - z[i - 1]) <= limits.max_step_m;
      ASSERT_EQ(along[i], want_along) << "seed " << seed << " return " << k;
      ASSERT_EQ(linked[i], want_linked ? 1 : 0) << "seed " << seed << " return " << k;
      linked_total += want_linked ? 1 : 0;
      ++links_total;
    }
  }
  EXPECT_GT(linked_total, 100);
  EXPECT_LT(linked_total, links_total - 100);
}

}  // namespace
}  // namespace drivable::pipeline
