// E21 (docs/perception.md): the field beyond a verge. Field seeds from the first walk, the adoption of the field's
// range-map components, and the second walk's bridge from the blind circle over the verge to the field.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "pipeline/stages/road_labelling.h"
#include "test/support/diagonal_column.h"

namespace drivable::pipeline {
namespace {

constexpr uint8_t kO = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr uint8_t kV = kShortVegetation, kT = kTallVegetation;

// ---------------------------------------------------------------------------------------- adopt_field_components

// A 4 x 10 range map: rows 0-1 are the road (flat, near the vehicle: anchored), rows 2-3 hold the field, 0.5 m
// lower (a separate component: the link between rows 1 and 2 breaks on the height).
class FieldComponents : public ::testing::Test {
 protected:
  static constexpr int kRows = 4, kCols = 10;
  std::vector<float> x, y, z, r;
  std::vector<uint8_t> candidate = std::vector<uint8_t>(kRows * kCols, 1), road = std::vector<uint8_t>(kRows * kCols);
  std::vector<int32_t> parent = std::vector<int32_t>(kRows * kCols), size = std::vector<int32_t>(kRows * kCols);
  void SetUp() override {
    for (int row = 0; row < kRows; ++row) {
      for (int c = 0; c < kCols; ++c) {
        x.push_back(1.0f + static_cast<float>(row));
        y.push_back(0.1f * static_cast<float>(c));
        z.push_back(row < 2 ? 0.0f : -0.5f);
        r.push_back(1.0f);
      }
    }
    ComponentAnchor anchor;
    anchor.radius_m = 2.5f;  // rows 0 and 1 only
    ASSERT_EQ(keep_large_components(candidate, PointsView{x, y, z, r}, 0.1f, kRows, kCols, 5, anchor, parent, size, road),
              20);
  }
  int adopt(std::vector<int32_t> seeds, int min_pixels = 5) {
    return adopt_field_components(candidate, parent, size, min_pixels, kMinFieldSeeds, seeds, road);
  }
};

TEST_F(FieldComponents, TheFieldComponentOfTwoSeedsBecomesFieldRoad) {
  EXPECT_EQ(adopt({25, 37}), 20);
  for (int i = 0; i < kRows * kCols; ++i) EXPECT_EQ(road[static_cast<std::size_t>(i)], i < 20 ? 1 : kFieldRoad) << i;
}

TEST_F(FieldComponents, OneSeedAdoptsNothing) {
  EXPECT_EQ(adopt({25}), 0);
  for (int i = 20; i < kRows * kCols; ++i) EXPECT_EQ(road[static_cast<std::size_t>(i)], 0) << i;
}

TEST_F(FieldComponents, SeedsOnRoadOrOnASmallComponentAdoptNothing) {
  EXPECT_EQ(adopt({3, 14}), 0);             // on the road already
  EXPECT_EQ(adopt({25, 37}, 21), 0);        // the field's 20 pixels are too few
  candidate[25] = 0;
  EXPECT_EQ(adopt({25, 25}), 0);            // not a candidate
}

// ------------------------------------------------------------------------------------------ the walks of road_area

using Return = test::ColumnReturn;  // label defaults to ground

// One range-map column at 45 degrees on a grid of 0.2 m cells, as in road_vegetation_walk_test.cc.
class FieldWalk : public ::testing::Test, public test::WalkGrid {
 protected:
  FieldWalk() : WalkGrid(300) {}
  std::vector<int32_t> seeds = std::vector<int32_t>(4, -1);

  struct Walked {
    float reach;  // the farthest distance along the column that the road area covers
    int seeds;
  };
  Walked walk(const std::vector<Return>& column, bool record, bool bridge) {
    const test::DiagonalColumn c(column, grid);
    RoadGradeWalk grade{grid, step, obstacle, kRoadMaxGrade, 2.5f, c.vegetation};
    if (record) grade.field_seeds = seeds;
    grade.bridge_to_field = bridge;
    const int n = road_area(c.view(), c.road, c.rows(), 1, lut, 1.0f, scratch, area, c.label, &grade);
    return {test::diagonal_reach(area, grid, 29.0f), n};
  }
};

TEST_F(FieldWalk, AWalkFromTheRoadOverGrassSeedsItsFirstFieldPoint) {
  const std::vector<Return> column{{2, 0, 1, 0}, {4, 0, 1, 0}, {5, 0.15f, 0, kV}, {6, 0.15f, 0, kV},
                                   {8, 0, 0, 0}, {10, 0, 0, 0}, {12, 0, 0, 0}};
  const Walked w = walk(column, true, false);
  EXPECT_NEAR(w.reach, 12.0f, 0.3f);
  ASSERT_EQ(w.seeds, 1);
  EXPECT_EQ(seeds[0], 4);  // the return at 8 m, one seed per column
}

TEST_F(FieldWalk, AWalkThatStartsInGrassSeedsNothing) {
  // E20's start beside the blind circle (three grass returns, no road point): it may reach the field, but a misread
  // verge must not open the field for other columns.
  const std::vector<Return> column{{5, 0.15f, 0, kV}, {5.5f, 0.15f, 0, kV}, {6, 0.15f, 0, kV},
                                   {8, 0, 0, 0},      {10, 0, 0, 0},        {12, 0, 0, 0}};
  const Walked w = walk(column, true, false);
  EXPECT_NEAR(w.reach, 12.0f, 0.3f);
  EXPECT_EQ(w.seeds, 0);
}

// No road point: two grass tops that are ground (not vegetation), the verge's grass, then the field pixels.
std::vector<Return> verge_then_field() {
  return {{4, 0.2f, 0, 0},         {4.3f, 0.18f, 0, 0},     {5, 0.15f, 0, kV}, {6, 0.17f, 0, kV},
          {8, 0, kFieldRoad, 0},   {10, 0, kFieldRoad, 0},  {14, 0, kFieldRoad, 0}};
}

TEST_F(FieldWalk, TheBridgeReachesTheFieldFromTheBlindCircle) {
  EXPECT_NEAR(walk(verge_then_field(), false, true).reach, 14.0f, 0.3f);
  EXPECT_LT(walk(verge_then_field(), false, false).reach, 2.0f);  // without E21: the blind circle only
}

TEST_F(FieldWalk, TheBridgeNeedsGrassOnIt) {
  std::vector<Return> column = verge_then_field();
  column[2].vegetation = column[3].vegetation = 0;  // a flat strip of ground: no verge
  EXPECT_LT(walk(column, false, true).reach, 2.0f);
}

TEST_F(FieldWalk, TallGrassOrSomethingStandingBreaksTheBridge) {
  std::vector<Return> tall = verge_then_field();
  tall[3].vegetation = kT;
  EXPECT_LT(walk(tall, false, true).reach, 2.0f);
  std::vector<Return> standing = verge_then_field();
  standing[3] = {6, 0.6f, 0, 0, kO};  // 0.45 m above the lowest return before it
  EXPECT_LT(walk(standing, false, true).reach, 2.0f);
}

TEST_F(FieldWalk, LowTuftsOnTheBridgeAreCrossed) {
  std::vector<Return> tufts = verge_then_field();
  tufts[3] = {6, 0.25f, 0, 0, kO};  // 0.1 m above the lowest return: a grass top above the ground model
  EXPECT_NEAR(walk(tufts, false, true).reach, 14.0f, 0.3f);
  // More tufts in a row than kRoadWalkSkip: it ends.
  std::vector<Return> many{{4, 0.2f, 0, kV}, {4.3f, 0.25f, 0, 0, kO}, {4.6f, 0.25f, 0, 0, kO}, {5, 0.25f, 0, 0, kO},
                           {8, 0, kFieldRoad, 0}, {10, 0, kFieldRoad, 0}};
  EXPECT_LT(walk(many, false, true).reach, 2.0f);
}

TEST_F(FieldWalk, TheBridgeEndsAfterFifteenMetres) {
  // A grass top that is ground first (so no E20 start), grass every metre, the field after it: at 18 m, 14 m past
  // the first return, it is reached; at 21 m (17 m) it is not.
  const auto column = [](float field_m) {
    std::vector<Return> c{{4, 0.2f, 0, 0}};
    for (float d = 5.0f; d < field_m - 0.5f; d += 1.0f) c.push_back({d, 0.15f, 0, kV});
    c.push_back({field_m, 0, kFieldRoad, 0});
    c.push_back({field_m + 2.0f, 0, kFieldRoad, 0});
    return c;
  };
  EXPECT_NEAR(walk(column(18.0f), false, true).reach, 20.0f, 0.3f);
  EXPECT_LT(walk(column(21.0f), false, true).reach, 2.0f);
}

}  // namespace
}  // namespace drivable::pipeline
