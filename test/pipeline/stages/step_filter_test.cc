// Fill seams versus kerbs (step_filter.h, E11 and E18).
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "pipeline/stages/step_filter.h"

namespace drivable::pipeline {
namespace {

TEST(StepFilter, AFillSeamAlongTheLineOfSightIsNoStepButAKerbAcrossItIs) {
  // Vehicle at cell (10, 10) of 40 x 21. Ahead (rows 20-21), the model height jumps 0.3 m from row 20 to row 21 (two
  // fills meeting): radial, the cells have no returns -> cleared. At rows 30-31 the same jump on cells with returns:
  // (31, 10) lies straight ahead -> cleared too (E18, a ring on a grade); (31, 16) lies 16 degrees aside, outside
  // E18's cone -> kept. In row 25, columns 14 | 15 step 0.15 m sideways (a kerb seen ahead, tangential) -> kept.
  const GridShape g{40, 21, 0.2f, 10, 10};
  const GroundModelParams p;
  const float flat = g_from_height(0.0f, p.height_limit_m), high = g_from_height(0.3f, p.height_limit_m);
  std::vector<float> model(g.cells(), flat);
  std::vector<uint16_t> points(g.cells(), 0);
  std::vector<uint8_t> step(g.cells(), 0);
  const auto at = [&](int r, int c) { return static_cast<std::size_t>(g.index(r, c)); };
  for (int r = 21; r < 30; ++r)
    for (int c = 0; c < g.cols; ++c) model[at(r, c)] = high;
  for (int r = 31; r < 40; ++r)
    for (int c = 0; c < g.cols; ++c) model[at(r, c)] = g_from_height(0.6f, p.height_limit_m);
  step[at(21, 10)] = 1;
  step[at(31, 10)] = 1;
  points[at(31, 10)] = 3;
  step[at(31, 16)] = 1;
  points[at(31, 16)] = 3;
  for (int c = 15; c < g.cols; ++c) model[at(25, c)] = g_from_height(0.45f, p.height_limit_m);
  step[at(25, 15)] = 1;
  EXPECT_EQ(drop_radial_fill_steps(model, points, g, p, step), 2);
  EXPECT_EQ(step[at(21, 10)], 0);
  EXPECT_EQ(step[at(31, 10)], 0);
  EXPECT_EQ(step[at(31, 16)], 1);
  EXPECT_EQ(step[at(25, 15)], 1);
}

TEST(StepFilter, BesideTheVehicleTheLineOfSightRunsAlongTheRow) {
  // Vehicle at (10, 10); cell (10, 18) lies beside it. A jump between columns 17 | 18 is radial there (cleared); a
  // jump between rows 9 | 10 at column 18 is tangential (kept).
  const GridShape g{21, 21, 0.2f, 10, 10};
  const GroundModelParams p;
  std::vector<float> model(g.cells(), g_from_height(0.0f, p.height_limit_m));
  std::vector<uint16_t> points(g.cells(), 0);
  std::vector<uint8_t> step(g.cells(), 0);
  const auto at = [&](int r, int c) { return static_cast<std::size_t>(g.index(r, c)); };
  for (int r = 0; r < g.rows; ++r)
    for (int c = 18; c < g.cols; ++c) model[at(r, c)] = g_from_height(0.3f, p.height_limit_m);
  step[at(10, 18)] = 1;
  EXPECT_EQ(drop_radial_fill_steps(model, points, g, p, step), 1);
  EXPECT_EQ(step[at(10, 18)], 0);

  std::vector<float> model2(g.cells(), g_from_height(0.0f, p.height_limit_m));
  for (int r = 10; r < g.rows; ++r) model2[at(r, 18)] = g_from_height(0.3f, p.height_limit_m);
  step[at(10, 18)] = 1;
  EXPECT_EQ(drop_radial_fill_steps(model2, points, g, p, step), 0);
  EXPECT_EQ(step[at(10, 18)], 1);
}

}  // namespace
}  // namespace drivable::pipeline
