// E25 (docs/perception.md): a walk that E14 paused over low obstacle returns (grass tufts of a verge) and that cannot
// resume bridges to the field (E21) from the return past the pause; a pause over something standing does not.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "pipeline/stages/road_labelling.h"
#include "test/support/diagonal_column.h"

namespace drivable::pipeline {
namespace {

constexpr uint8_t kO = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr uint8_t kV = kShortVegetation;

using Return = test::ColumnReturn;  // label defaults to ground

// One range-map column at 45 degrees, as in road_field_test.cc.
class FieldPause : public ::testing::Test, public test::WalkGrid {
 protected:
  FieldPause() : WalkGrid(300) {}

  float reach(const std::vector<Return>& column, bool bridge) {
    const test::DiagonalColumn c(column, grid);
    RoadGradeWalk grade{grid, step, obstacle, kRoadMaxGrade, 2.5f, c.vegetation};
    grade.bridge_to_field = bridge;
    road_area(c.view(), c.road, c.rows(), 1, lut, 1.0f, scratch, area, c.label, &grade);
    return test::diagonal_reach(area, grid, 29.0f);
  }
};

// Road to 4 m; a tuft labelled obstacle `tuft_m` above the road at 4.5 m; a grass top that is ground but not
// vegetation 2 m on (too far for E20's verge face, and 0.18 m above the road: E14 does not resume on it); grass at
// 7 m; the field's pixels from 9 m.
std::vector<Return> verge_with_tuft(float tuft_m) {
  return {{2, 0, 1, 0},       {4, 0, 1, 0},           {4.5f, tuft_m, 0, 0, kO},  {6.5f, 0.18f, 0, 0},
          {7, 0.15f, 0, kV},  {9, 0, kFieldRoad, 0},  {11, 0, kFieldRoad, 0},    {14, 0, kFieldRoad, 0}};
}

TEST_F(FieldPause, ALowPauseThatCannotResumeBridgesToTheField) {
  EXPECT_NEAR(reach(verge_with_tuft(0.15f), true), 14.0f, 0.3f);
  // Without the second walk's bridge (E21 off) the walk ends at the tuft, half way past the last road point (E15).
  EXPECT_LT(reach(verge_with_tuft(0.15f), false), 5.0f);
}

TEST_F(FieldPause, APauseOverSomethingStandingDoesNotBridge) {
  // 0.4 m above the road: an occluder (E14), not a tuft; the ground past it is not at the road's height.
  EXPECT_LT(reach(verge_with_tuft(0.4f), true), 5.0f);
}

TEST_F(FieldPause, AllTheReturnsPausedOverWereVettedLow) {
  // Four tufts in a row (a verge's face seen by dense beams): E14's rise vetted them against the road's height, so
  // the bridge starts past them with its own tuft budget.
  const std::vector<Return> face{{2, 0, 1, 0},           {4, 0, 1, 0},           {4.5f, 0.15f, 0, 0, kO},
                                 {4.6f, 0.2f, 0, 0, kO},  {4.7f, 0.2f, 0, 0, kO}, {4.8f, 0.22f, 0, 0, kO},
                                 {6.5f, 0.18f, 0, 0},     {7, 0.15f, 0, kV},      {9, 0, kFieldRoad, 0},
                                 {11, 0, kFieldRoad, 0}};
  EXPECT_NEAR(reach(face, true), 11.0f, 0.3f);
}

TEST_F(FieldPause, TheBridgeKeepsItsLimits) {
  // Past the pause, three tufts in a row on the bridge are more than it crosses (kRoadWalkSkip).
  std::vector<Return> tufts{{2, 0, 1, 0},          {4, 0, 1, 0},           {4.5f, 0.15f, 0, 0, kO},
                            {6.5f, 0.18f, 0, 0},     {6.7f, 0.2f, 0, 0, kO}, {6.8f, 0.2f, 0, 0, kO},
                            {6.9f, 0.2f, 0, 0, kO},  {7.2f, 0.15f, 0, kV},   {9, 0, kFieldRoad, 0},
                            {11, 0, kFieldRoad, 0}};
  EXPECT_LT(reach(tufts, true), 5.0f);
  // No grass between the tuft and the field: no verge.
  std::vector<Return> bare = verge_with_tuft(0.15f);
  bare[4].vegetation = 0;
  EXPECT_LT(reach(bare, true), 5.0f);
}

}  // namespace
}  // namespace drivable::pipeline
