// The AVX2 path of the Eq. 7 extremum filter (ground_model.h, eight cells per step) against the SSE2 path and the
// one-cell equation in the order the header states, bit for bit, on the whole grid and in boxes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "pipeline/stages/front_simd.h"
#include "pipeline/stages/ground_model.h"
#include "test/support/equation7_reference.h"

namespace drivable::pipeline {
namespace {

// Grey values with unknown cells, ties (a few levels) and flat patches where the dilation copied one value.
std::vector<float> random_model(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> src(static_cast<std::size_t>(rows * cols));
  for (float& v : src) {
    const float k = u(rng);
    v = k < 0.25f ? 0.0f : (k < 0.5f ? 128.0f + static_cast<float>(static_cast<int>(4.0f * u(rng))) : 120.0f + 20.0f * u(rng));
  }
  for (int r = 10; r < 20; ++r)
    for (int c = 30; c < 60; ++c) src[static_cast<std::size_t>(r * cols + c)] = 130.0f;
  return src;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(GroundExtremumAvx2, EightCellPathEqualsTheSse2PathAndTheOneCellEquation) {
  if (!front_avx2_available()) GTEST_SKIP() << "NO AVX2 ON THIS PROCESSOR: only the SSE2 path was checked";
  const int rows = 47, cols = 93;  // interior columns 7..85: eight-cell steps, a four-cell step and a scalar tail
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const std::vector<float> src = random_model(rows, cols, seed);
    std::vector<float> sse2(src.size(), -1.0f), avx2(src.size(), -2.0f);
    extremum_filter(src, rows, cols, 3, 7, sse2, FrontSimd::kBaseline);
    extremum_filter(src, rows, cols, 3, 7, avx2, FrontSimd::kAvx2);
    EXPECT_TRUE(same_bits(avx2, sse2));
    int changed = 0;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const auto i = static_cast<std::size_t>(r * cols + c);
        ASSERT_EQ(avx2[i], test::equation7(src, rows, cols, r, c, 3, 7)) << r << "," << c;
        changed += avx2[i] != src[i] ? 1 : 0;
      }
    EXPECT_GT(changed, 50);  // the weighted mean was computed, not only copies
  }
}

TEST(GroundExtremumAvx2, BoxesGiveTheWholeGridValuesInsideAndLeaveTheRest) {
  const GridShape grid{47, 93, 0.2f, 20, 40};
  const std::vector<float> whole_src = random_model(grid.rows, grid.cols, 9);
  for (const CellBox box : {CellBox{0, 47, 0, 93}, CellBox{5, 40, 3, 90}, CellBox{12, 30, 20, 37}}) {
    // A src that is 0 outside the box, as the ground stage's.
    std::vector<float> src(whole_src.size(), 0.0f);
    for (int r = box.row0; r < box.row1; ++r)
      for (int c = box.col0; c < box.col1; ++c) src[static_cast<std::size_t>(grid.index(r, c))] = whole_src[static_cast<std::size_t>(grid.index(r, c))];
    std::vector<float> whole(src.size()), boxed(src.size(), -3.0f);
    extremum_filter(src, grid.rows, grid.cols, 3, 7, whole, FrontSimd::kBaseline);
    extremum_filter_box(src, grid, box, 3, 7, boxed, FrontSimd::kAvx2);
    for (int r = 0; r < grid.rows; ++r)
      for (int c = 0; c < grid.cols; ++c) {
        const auto i = static_cast<std::size_t>(grid.index(r, c));
        const bool inside = r >= box.row0 && r < box.row1 && c >= box.col0 && c < box.col1;
        if (inside) {
          ASSERT_EQ(std::memcmp(&boxed[i], &whole[i], sizeof(float)), 0) << r << "," << c;
        } else {
          ASSERT_EQ(boxed[i], -3.0f) << r << "," << c;
        }
      }
  }
}

}  // namespace
}  // namespace drivable::pipeline
