// bayes_decide (fusion.h) counts the cells of each (M1, M2, M3) combination in byte counters summed every 255
// blocks of sixteen cells: on maps far longer than that, dense and patchy, the decision, the probability and every
// count must equal the cell-by-cell rule of Eqs. 24-25.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/fusion.h"

namespace drivable::pipeline {
namespace {

TEST(FusionBlockCounts, CountsOfLongDenseMapsEqualTheCellByCellRule) {
  std::mt19937 rng(5);
  Posteriors post = Posteriors::uniform(0.7);
  post.p[0][0] = {0.55, 0.45};  // M1 alone hardly decides: the combinations differ in their decision
  post.p[1][1] = {0.35, 0.65};
  const double lambda = 0.9;
  for (const std::size_t n : {std::size_t{255 * 16}, std::size_t{255 * 16 + 1}, std::size_t{70001}}) {
    for (const float empty : {0.0f, 0.5f}) {
      std::uniform_real_distribution<float> u(0.0f, 1.0f);
      std::vector<uint8_t> m1(n), m2(n), m3(n);
      for (std::size_t c = 0; c < n; ++c) {
        const bool off = u(rng) < empty;
        m1[c] = !off && u(rng) < 0.5f ? 1 : 0;
        m2[c] = !off && u(rng) < 0.5f ? 1 : 0;
        m3[c] = !off && u(rng) < 0.5f ? (u(rng) < 0.5f ? 1 : 255) : 0;  // any non-zero byte says drivable
      }
      std::vector<uint8_t> d(n, 9);
      std::vector<float> prob(n, -1.0f);
      FusionCounts counts;
      bayes_decide(m1, m2, m3, post, lambda, d, prob, counts);
      FusionCounts expected;
      std::size_t wrong = 0;
      for (std::size_t c = 0; c < n; ++c) {
        const std::array<bool, kClassifiers> says{m1[c] != 0, m2[c] != 0, m3[c] != 0, m2[c] != 0 && m3[c] != 0};
        if (!says[0] && !says[1] && !says[2]) {
          wrong += d[c] != 0 || prob[c] != 0.0f;
          continue;
        }
        double p1 = 0.0, p2 = 0.0;
        for (std::size_t i = 0; i < kClassifiers; ++i) {
          const std::size_t j = says[i] ? 0 : 1;
          const double w = i == 3 ? lambda : 1.0;
          p1 += w * post.p[i][j][0];
          p2 += w * post.p[i][j][1];
        }
        const bool yes = static_cast<float>(p1) > static_cast<float>(p2);
        wrong += d[c] != (yes ? 1 : 0) || prob[c] != static_cast<float>(p1) / (static_cast<float>(p1) + static_cast<float>(p2));
        ++expected.candidates;
        expected.drivable += yes;
        for (std::size_t i = 0; i < kClassifiers; ++i) ++(yes ? expected.in_drivable : expected.in_other)[i][says[i] ? 0 : 1];
      }
      EXPECT_EQ(wrong, 0u) << n << " cells";
      EXPECT_EQ(counts.candidates, expected.candidates);
      EXPECT_EQ(counts.drivable, expected.drivable);
      EXPECT_EQ(counts.in_drivable, expected.in_drivable);
      EXPECT_EQ(counts.in_other, expected.in_other);
      EXPECT_GT(expected.drivable, 0);
      EXPECT_LT(expected.drivable, expected.candidates);
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline
