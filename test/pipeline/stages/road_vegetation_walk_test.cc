// E20 in the road-area walk (road_area with RoadGradeWalk::vegetation): one range-map column at 45 degrees, off
// the vehicle's corridor, on a grid of 0.2 m cells.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "pipeline/stages/road_labelling.h"
#include "test/support/diagonal_column.h"

namespace drivable::pipeline {
namespace {

constexpr uint8_t kV = kShortVegetation, kT = kTallVegetation;

using Return = test::ColumnReturn;  // every return labelled ground

class VegetationWalk : public ::testing::Test, public test::WalkGrid {
 protected:
  VegetationWalk() : WalkGrid(200) {}

  // The farthest distance along the column that the road area covers.
  float reach(const std::vector<Return>& column, bool with_vegetation = true) {
    const test::DiagonalColumn c(column, grid);
    const RoadGradeWalk walk{grid, step, obstacle, kRoadMaxGrade, 2.5f,
                             with_vegetation ? std::span<const uint8_t>(c.vegetation) : std::span<const uint8_t>()};
    road_area(c.view(), c.road, c.rows(), 1, lut, 1.0f, scratch, area, c.label, &walk);
    return test::diagonal_reach(area, grid, 19.0f);
  }
};

TEST_F(VegetationWalk, TheWalkCrossesShortGrassToTheFieldBeyondOffTheCorridor) {
  // Road at 2 and 4 m, grass tops 0.15 m at 5 and 6 m, the field (ground, not road) at 8, 10, 12 m: the walk goes on
  // to 12 m. Without the vegetation class it ends with the road (half way to the grass, E15: 4.5 m), and off the
  // corridor the grade walk does not take the field either.
  const std::vector<Return> column{{2, 0, 1, 0}, {4, 0, 1, 0}, {5, 0.15f, 0, kV}, {6, 0.15f, 0, kV},
                                   {8, 0, 0, 0}, {10, 0, 0, 0}, {12, 0, 0, 0}};
  EXPECT_NEAR(reach(column), 12.0f, 0.3f);
  EXPECT_LT(reach(column, false), 5.0f);
  // A step cell on the field at 9 m still ends the walk before it.
  step[static_cast<std::size_t>(grid.cell_of(9.0f * std::sqrt(0.5f), 9.0f * std::sqrt(0.5f)))] = 1;
  const float stepped = reach(column);
  EXPECT_GT(stepped, 7.5f);
  EXPECT_LT(stepped, 9.5f);
}

TEST_F(VegetationWalk, TallGrassEndsTheWalk) {
  const std::vector<Return> column{{2, 0, 1, 0}, {4, 0, 1, 0}, {5, 0.35f, 0, kT}, {6, 0.35f, 0, kT},
                                   {8, 0, 0, 0}, {10, 0, 0, 0}};
  EXPECT_LT(reach(column), 5.0f);
}

TEST_F(VegetationWalk, TheVergeFaceIsSteppedOverWhenGrassFollows) {
  // Between the road and the grass the ring climbs the strip's face: returns at 4.3 and 4.4 m, 0.1 and 0.2 m up,
  // not vegetation. Grass within 1.5 m past the last road point: the walk goes on; a sidewalk (flat, not
  // vegetation) after the same face: it ends.
  const std::vector<Return> verge{{2, 0, 1, 0},       {4, 0, 1, 0},       {4.3f, 0.1f, 0, 0}, {4.4f, 0.2f, 0, 0},
                                  {5, 0.15f, 0, kV},  {6, 0.15f, 0, kV},  {8, 0, 0, 0},       {10, 0, 0, 0}};
  EXPECT_NEAR(reach(verge), 10.0f, 0.3f);
  const std::vector<Return> kerb{{2, 0, 1, 0},      {4, 0, 1, 0},      {4.3f, 0.1f, 0, 0}, {4.4f, 0.2f, 0, 0},
                                 {5, 0.2f, 0, 0},   {6, 0.2f, 0, 0},   {8, 0.2f, 0, 0},    {10, 0.2f, 0, 0}};
  EXPECT_LT(reach(kerb), 5.0f);
}

TEST_F(VegetationWalk, AColumnStartsInGrassOnlyOnThreeGrassReturns) {
  // No road in the column (the road beside the vehicle is in the blind circle): three grass returns first, then
  // the field: the walk starts there and reaches 12 m. Two grass returns only: no walk (the blind circle only).
  const std::vector<Return> three{{5, 0.15f, 0, kV}, {5.5f, 0.15f, 0, kV}, {6, 0.15f, 0, kV},
                                  {8, 0, 0, 0},      {10, 0, 0, 0},        {12, 0, 0, 0}};
  EXPECT_NEAR(reach(three), 12.0f, 0.3f);
  const std::vector<Return> two{{5, 0.15f, 0, kV}, {5.5f, 0.15f, 0, kV}, {8, 0, 0, 0}, {10, 0, 0, 0}, {12, 0, 0, 0}};
  EXPECT_LT(reach(two), 5.0f);
}

}  // namespace
}  // namespace drivable::pipeline
