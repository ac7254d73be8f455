// Fusion (Eqs. 24-30, 32) and the ego-motion move of the previous area, on cells with hand-computed results.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "pipeline/stages/fusion.h"

namespace drivable::pipeline {
namespace {

TEST(Fusion, BayesDecisionOfOneCellWithKnownPosteriors) {
  // Every classifier right with 0.7; cell: M1 = 0, M2 = 1, M3 = 1, so M4 = 1.
  // p1 = 0.3 + 0.7 + 0.7 + 1.2 * 0.7 = 2.54, p2 = 0.7 + 0.3 + 0.3 + 1.2 * 0.3 = 1.66 -> drivable, 2.54 / 4.2.
  // Second cell: M1 = 0, M2 = 1, M3 = 0 (M4 = 0): p1 = 0.3 + 0.7 + 0.3 + 0.36 = 1.66 < p2 = 2.54 -> not drivable.
  // Third cell: outside M (all zero).
  const std::vector<uint8_t> m1{0, 0, 0}, m2{1, 1, 0}, m3{1, 0, 0};
  std::vector<uint8_t> d(3, 9);
  std::vector<float> prob(3, -1.0f);
  FusionCounts counts;
  bayes_decide(m1, m2, m3, Posteriors::uniform(0.7), 1.2, d, prob, counts);
  EXPECT_EQ(d, (std::vector<uint8_t>{1, 0, 0}));
  EXPECT_NEAR(prob[0], 2.54 / 4.2, 1e-6);
  EXPECT_NEAR(prob[1], 1.66 / 4.2, 1e-6);
  EXPECT_EQ(prob[2], 0.0f);
  EXPECT_EQ(counts.candidates, 2);
  EXPECT_EQ(counts.drivable, 1);
  // M2 said drivable on both cells of M: one decided drivable, one not.
  EXPECT_EQ(counts.in_drivable[1][0], 1);
  EXPECT_EQ(counts.in_other[1][0], 1);
  // M1 said not drivable on both.
  EXPECT_EQ(counts.in_drivable[0][1], 1);
  EXPECT_EQ(counts.in_other[0][1], 1);
}

TEST(Fusion, LambdaWeighsTheIntersection) {
  // M1 = 1, M2 = 1, M3 = 0 (M4 = 0) with posteriors 0.7: p1 = 0.7 + 0.7 + 0.3 + lambda * 0.3,
  // p2 = 0.3 + 0.3 + 0.7 + lambda * 0.7. lambda = 1.2: p1 = 2.06 < p2 = 2.14 -> not drivable;
  // lambda = 0.5: p1 = 1.85 > p2 = 1.65 -> drivable.
  const std::vector<uint8_t> m1{1}, m2{1}, m3{0};
  std::vector<uint8_t> d(1);
  std::vector<float> prob(1);
  FusionCounts counts;
  bayes_decide(m1, m2, m3, Posteriors::uniform(0.7), 1.2, d, prob, counts);
  EXPECT_EQ(d[0], 0);
  bayes_decide(m1, m2, m3, Posteriors::uniform(0.7), 0.5, d, prob, counts);
  EXPECT_EQ(d[0], 1);
}

TEST(Fusion, PosteriorsOfEquations26To29AreNormalisedAndClamped) {
  FusionCounts c;
  c.candidates = 10;
  c.drivable = 4;
  // Classifier 0 said drivable on 3 of the 4 drivable cells and on 1 of the 6 others.
  c.in_drivable[0] = {3, 1};
  c.in_other[0] = {1, 5};
  // Eq. 26: t1 = 3 / (4 + 1) = 0.6, t2 = 1 / (6 + 1) = 0.142857; Eq. 27: 0.6 / 0.742857 = 0.807692, 0.192308.
  // Given "not drivable": t1 = 1 / 5 = 0.2, t2 = 5 / 7 = 0.714286 -> 0.21875, 0.78125.
  const Posteriors p = estimate_posteriors(c, 0.1, 0.9);
  EXPECT_NEAR(p.p[0][0][0], 0.807692, 1e-5);
  EXPECT_NEAR(p.p[0][0][1], 0.192308, 1e-5);
  EXPECT_NEAR(p.p[0][1][0], 0.21875, 1e-5);
  EXPECT_NEAR(p.p[0][1][1], 0.78125, 1e-5);
  // Classifier 1 said drivable exactly on the drivable cells: 4/5 vs 0 -> 1.0 and 0.0, clamped to 0.9 / 0.1.
  c.in_drivable[1] = {4, 0};
  c.in_other[1] = {0, 6};
  const Posteriors q = estimate_posteriors(c, 0.1, 0.9);
  EXPECT_DOUBLE_EQ(q.p[1][0][0], 0.9);
  EXPECT_DOUBLE_EQ(q.p[1][0][1], 0.1);
}

TEST(Fusion, SmoothingOfEquation30IsTheMeanOfTheWindow) {
  std::array<Posteriors, 4> h{Posteriors::uniform(0.9), Posteriors::uniform(0.7), Posteriors::uniform(0.5),
                              Posteriors::uniform(0.5)};
  const Posteriors m = mean_posteriors(h);
  EXPECT_NEAR(m.p[2][0][0], (0.9 + 0.7 + 0.5 + 0.5) / 4.0, 1e-12);
  EXPECT_NEAR(m.p[2][0][1], (0.1 + 0.3 + 0.5 + 0.5) / 4.0, 1e-12);
}

TEST(Fusion, VotingOfEquation32) {
  const std::vector<uint8_t> m1{1, 1, 0, 0}, m2{1, 0, 1, 0}, m3{1, 1, 0, 0};
  std::vector<uint8_t> d(4);
  std::vector<float> prob(4);
  vote_decide(m1, m2, m3, 2, d, prob);
  EXPECT_EQ(d, (std::vector<uint8_t>{1, 1, 0, 0}));
  vote_decide(m1, m2, m3, 3, d, prob);
  EXPECT_EQ(d, (std::vector<uint8_t>{1, 0, 0, 0}));
  EXPECT_FLOAT_EQ(prob[1], 2.0f / 3.0f);
}

TEST(Fusion, PreviousAreaMovesWithTheVehicle) {
  // 20 x 20 cells of 0.2 m, vehicle at (10, 10). Last scan: one drivable cell at (14, 10) (x = 0.8..1.0 m).
  const GridShape g{20, 20, 0.2f, 10, 10};
  std::vector<uint8_t> prev(g.cells(), 0), moved(g.cells(), 9);
  prev[static_cast<std::size_t>(g.index(14, 10))] = 1;
  // The vehicle drove 0.6 m forward: that cell is now 0.2..0.4 m ahead, row 11.
  EgoPose a, b;
  a.valid = b.valid = true;
  b.x = 0.6;
  move_previous(prev, g, PlanarMotion::between(a, b), moved);
  EXPECT_EQ(moved[static_cast<std::size_t>(g.index(11, 10))], 1);
  EXPECT_EQ(moved[static_cast<std::size_t>(g.index(14, 10))], 0);
  // Turning left by 90 degrees on the spot: the cell centre (0.9, 0.1) is now at (0.1, -0.9) on the right: (10, 5).
  EgoPose c = a;
  c.yaw = std::numbers::pi / 2.0;
  move_previous(prev, g, PlanarMotion::between(a, c), moved);
  EXPECT_EQ(moved[static_cast<std::size_t>(g.index(10, 5))], 1);
  // Without a pose the vehicle is still.
  EgoPose none;
  move_previous(prev, g, PlanarMotion::between(none, b), moved);
  EXPECT_EQ(moved, prev);
}

}  // namespace
}  // namespace drivable::pipeline
