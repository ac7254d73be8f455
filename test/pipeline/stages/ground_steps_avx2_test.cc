// The AVX2 flag pass of mark_steps_box (ground_model.h, eight cells per step) against the SSE2 pass: the same marks
// and counts on random models with kerb-like jumps, in boxes of several widths (the vector loops and their tails).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/front_simd.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {
namespace {

TEST(GroundStepsAvx2, EightCellFlagPassGivesTheSse2Marks) {
  if (!front_avx2_available()) GTEST_SKIP() << "NO AVX2 ON THIS PROCESSOR: only the SSE2 path ran";
  const GridShape grid{53, 101, 0.2f, 26, 50};
  const GroundModelParams p;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  int marked = 0;
  for (int trial = 0; trial < 3; ++trial) {
    // Heights on levels 0.04 m apart (one level is no step, two are), some unknown cells, a kerb row.
    std::vector<float> g(grid.cells());
    for (float& v : g) v = u(rng) < 0.15f ? 0.0f : g_from_height(0.04f * static_cast<float>(static_cast<int>(4.0f * u(rng))), p.height_limit_m);
    for (int c = 0; c < grid.cols; ++c) g[static_cast<std::size_t>(grid.index(30, c))] = g_from_height(0.3f, p.height_limit_m);
    for (const CellBox box : {CellBox::whole(grid), CellBox{2, 50, 3, 97}, CellBox{10, 20, 40, 49}, CellBox{0, 53, 5, 14}}) {
      std::vector<uint8_t> sse2(grid.cells(), 7), avx2(grid.cells(), 7);
      const int n_sse2 = mark_steps_box(g, grid, box, p, sse2, FrontSimd::kBaseline);
      const int n_avx2 = mark_steps_box(g, grid, box, p, avx2, FrontSimd::kAvx2);
      EXPECT_EQ(n_avx2, n_sse2);
      EXPECT_EQ(avx2, sse2);
      marked += n_sse2;
    }
  }
  EXPECT_GT(marked, 100);  // steps were found, so the flags were compared where they are set
}

}  // namespace
}  // namespace drivable::pipeline
