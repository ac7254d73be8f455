// What something standing does to the road area (road_labelling.h, road_area). E27: a walk that resumes past an
// occluder more than kOccludedGapM on leaves the hidden interval out of the area, per bin the part that no column of
// the bin covers. E30: a walk that ends at a standing face reaches the face's foot.
#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <numbers>
#include <utility>
#include <vector>

#include "pipeline/stages/road_labelling.h"

namespace drivable::pipeline {
namespace {

constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround);
constexpr auto kO = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr int kBins = 36;  // 10-degree bins

// One range-map column: its returns from the lowest beam up, along the azimuth of the column.
struct Return {
  float d, z;
  uint8_t road, label;
};
Return road_at(float d) { return {d, 0.0f, 1, kG}; }
Return box_at(float d) { return {d, 1.0f, 0, kO}; }
Return obstacle_at(float d, float z) { return {d, z, 0, kO}; }

// Columns of the same length laid out as a range map (row-major), each along its azimuth in degrees.
struct Scene {
  GridShape g{300, 120, 0.2f, 10, 60};  // x from -2 to 58 m, y from -12 to 12 m
  PolarLut lut;
  std::vector<float> x, y, z, r;
  std::vector<uint8_t> road, label, area = std::vector<uint8_t>(g.cells());

  Scene(const std::vector<std::vector<Return>>& columns, const std::vector<float>& azimuth_deg) {
    lut.build(g, kBins);
    const std::size_t rows = columns.front().size(), cols = columns.size();
    rows_ = static_cast<int>(rows), cols_ = static_cast<int>(cols);
    x.resize(rows * cols), y.resize(rows * cols), z.resize(rows * cols), r.resize(rows * cols);
    road.resize(rows * cols), label.resize(rows * cols);
    for (std::size_t c = 0; c < cols; ++c) {
      const float a = azimuth_deg[c] * std::numbers::pi_v<float> / 180.0f;
      for (std::size_t k = 0; k < rows; ++k) {
        const std::size_t i = k * cols + c;
        const Return& p = columns[c][k];
        x[i] = p.d * std::cos(a), y[i] = p.d * std::sin(a), z[i] = p.z, r[i] = 1.0f;
        road[i] = p.road, label[i] = p.label;
      }
    }
  }
  void run(std::size_t scratch_bins) {
    std::vector<float> scratch(scratch_bins * kBins);
    road_area(PointsView{x, y, z, r}, road, rows_, cols_, lut, 1.0f, scratch, area, label);
  }
  int rows_ = 0, cols_ = 0;
  // The area cell at distance d along azimuth 5 degrees (the centre of bin 0).
  [[nodiscard]] uint8_t at(float d) const {
    const float a = 5.0f * std::numbers::pi_v<float> / 180.0f;
    return area[static_cast<std::size_t>(g.cell_of(d * std::cos(a), d * std::sin(a)))];
  }
};

Scene one_column(const std::vector<Return>& returns) { return Scene({returns}, {5.0f}); }
Scene two_columns(const std::vector<Return>& a, const std::vector<Return>& b) {
  return Scene({a, b}, {4.0f, 6.0f});  // both in bin 0
}

TEST(RoadOccludedHole, TheRoadPastALongShadowCountsAndTheShadowDoesNot) {
  // Road at 2 m, a box at 4 and 4.5 m, road again at 20 and 21 m: 18 m hidden, more than kOccludedGapM.
  Scene s = one_column({road_at(2.0f), box_at(4.0f), box_at(4.5f), road_at(20.0f), road_at(21.0f)});
  s.run(5);
  // Cell centres lie within 0.15 m of the distances sampled.
  EXPECT_EQ(s.at(2.5f), 1);
  EXPECT_EQ(s.at(3.7f), 1);   // the road's edge: the box's foot, 4 m (its face, E30)
  EXPECT_EQ(s.at(4.3f), 0);   // the hidden interval starts there
  EXPECT_EQ(s.at(12.0f), 0);  // the box's shadow
  EXPECT_EQ(s.at(19.7f), 0);
  EXPECT_EQ(s.at(20.3f), 1);  // the road seen past the box
  EXPECT_EQ(s.at(20.7f), 1);
  EXPECT_EQ(s.at(21.5f), 0);
}

TEST(RoadOccludedHole, WithoutTheScratchForIntervalsTheWalkEndsAtTheOccluder) {
  Scene s = one_column({road_at(2.0f), box_at(4.0f), box_at(4.5f), road_at(20.0f), road_at(21.0f)});
  s.run(2);
  EXPECT_EQ(s.at(3.7f), 1);
  EXPECT_EQ(s.at(4.3f), 0);
  EXPECT_EQ(s.at(20.5f), 0);
}

TEST(RoadOccludedHole, NoFartherThanKOccludedHoleM) {
  const float resume = 2.0f + kOccludedHoleM + 1.0f;
  Scene s = one_column({road_at(2.0f), box_at(4.0f), box_at(4.5f), road_at(resume), road_at(resume + 1.0f)});
  s.run(5);
  EXPECT_EQ(s.at(3.7f), 1);
  EXPECT_EQ(s.at(4.3f), 0);
  EXPECT_EQ(s.at(resume + 0.5f), 0);
}

TEST(RoadOccludedHole, ASecondLongPauseEndsTheWalk) {
  // Past the first box (hidden 4 -> 20 m) a second at 23 m hides the road to 40 m: the walk ends at the second box's
  // face, 23 m (E30).
  Scene s = one_column({road_at(2.0f), box_at(4.0f), road_at(20.0f), road_at(21.0f), box_at(23.0f), road_at(40.0f)});
  s.run(5);
  EXPECT_EQ(s.at(20.5f), 1);
  EXPECT_EQ(s.at(22.7f), 1);
  EXPECT_EQ(s.at(23.3f), 0);
  EXPECT_EQ(s.at(40.0f), 0);
}

TEST(RoadOccludedHole, AShortPauseStillClaimsItsGapAsE14Does) {
  // Hidden 2 -> 9 m, within kOccludedGapM: no interval, the area is whole up to the last road point.
  Scene s = one_column({road_at(2.0f), box_at(4.0f), box_at(4.5f), road_at(9.0f), road_at(10.0f)});
  s.run(5);
  EXPECT_EQ(s.at(6.0f), 1);
  EXPECT_EQ(s.at(9.7f), 1);
}

TEST(RoadOccludedHole, AColumnWithoutAnIntervalCoversItsPartOfTheBinsInterval) {
  // Column A: road to 2 m, box at 4 m, road at 20-21 m (interval from 4 m). Column B in the same bin: road to 8 m,
  // then a kerb (ground, not road, 0.2 m up) at 9 m. The bin's interval starts at B's reach, 8.5 m.
  const Return kerb{9.0f, 0.2f, 0, kG};
  Scene s = two_columns({road_at(2.0f), box_at(4.0f), road_at(20.0f), road_at(21.0f)},
                        {road_at(2.0f), road_at(5.0f), road_at(8.0f), kerb});
  s.run(5);
  EXPECT_EQ(s.at(6.0f), 1);
  EXPECT_EQ(s.at(8.3f), 1);
  EXPECT_EQ(s.at(12.0f), 0);
  EXPECT_EQ(s.at(20.5f), 1);
}

TEST(RoadOccludedHole, TwoColumnsIntervalsIntersect) {
  // A hides 4 -> 20 m, B hides 4 -> 14 m and sees road from 14 to 25 m: the bin's interval is 4 -> 14 m.
  Scene s = two_columns({road_at(2.0f), box_at(4.0f), road_at(20.0f), road_at(21.0f)},
                        {road_at(2.0f), box_at(4.0f), road_at(14.0f), road_at(25.0f)});
  s.run(5);
  EXPECT_EQ(s.at(10.0f), 0);
  EXPECT_EQ(s.at(14.5f), 1);
  EXPECT_EQ(s.at(17.0f), 1);  // hidden from A, seen by B
  EXPECT_EQ(s.at(24.5f), 1);
}

TEST(RoadOccludedHole, IntervalsThatDoNotOverlapLeaveNoHole) {
  // A hides 4 -> 14 m. B sees road at 2 and 14 m, then a box at 15 m hides 15 -> 30 m. B's interval starts past the
  // end of A's: nothing is hidden from both, and the bin keeps no interval.
  Scene s = two_columns({road_at(2.0f), box_at(4.0f), road_at(14.0f), road_at(30.0f)},
                        {road_at(2.0f), road_at(14.0f), box_at(15.0f), road_at(30.0f)});
  s.run(5);
  EXPECT_EQ(s.at(10.0f), 1);
  EXPECT_EQ(s.at(20.0f), 1);
  EXPECT_EQ(s.at(29.5f), 1);
}

// Road at 2, 4 and 6 m, then `rest`: the E30 columns.
std::vector<Return> road_to_6m_then(std::initializer_list<Return> rest) {
  std::vector<Return> column{road_at(2.0f), road_at(4.0f), road_at(6.0f)};
  column.insert(column.end(), rest);
  return column;
}

TEST(RoadFaceFoot, AWalkThatEndsAtAWallReachesItsFoot) {
  // Road at 2, 4 and 6 m, a wall at 7.5 m (returns 0.3, 1 and 2 m up), nothing past it. Before E30 the column ended
  // paused and the area at the last road point, 6 m.
  Scene s = one_column(road_to_6m_then({obstacle_at(7.5f, 0.3f), obstacle_at(7.5f, 1.0f),
                        obstacle_at(7.5f, 2.0f)}));
  s.run(5);
  EXPECT_EQ(s.at(7.2f), 1);
  EXPECT_EQ(s.at(7.8f), 0);
}

TEST(RoadFaceFoot, NoFartherThanKRoadEdgeMaxGapMPastTheLastRoadPoint) {
  Scene s = one_column(road_to_6m_then({obstacle_at(9.0f, 0.5f), obstacle_at(9.0f, 1.5f)}));
  s.run(5);
  EXPECT_EQ(s.at(6.0f + kRoadEdgeMaxGapM - 0.3f), 1);
  EXPECT_EQ(s.at(6.0f + kRoadEdgeMaxGapM + 0.3f), 0);
}

TEST(RoadFaceFoot, ALowReturnWithTheFaceJustBehindItIsTheFoot) {
  // The first return past the road is 0.1 m up (the wall's foot, labelled obstacle); the face above it lies within
  // kFaceDepthM.
  Scene s = one_column(road_to_6m_then({obstacle_at(7.5f, 0.1f),
                        obstacle_at(7.5f + 0.5f * kFaceDepthM, 0.8f)}));
  s.run(5);
  EXPECT_EQ(s.at(7.2f), 1);
}

TEST(RoadFaceFoot, AKerbAndTheSidewalkBeyondItAreNoFace) {
  // A kerb face (0.1 m) at 7.5 m and the sidewalk top (0.15 m) at 8 m, both obstacle returns, and a wall 2 m behind
  // them: nothing standing within kFaceDepthM of the kerb, so the area ends at the last road point as before.
  Scene s = one_column(road_to_6m_then({obstacle_at(7.5f, 0.1f), obstacle_at(8.0f, 0.15f),
                        obstacle_at(9.5f, 1.0f)}));
  s.run(5);
  EXPECT_EQ(s.at(5.8f), 1);
  EXPECT_EQ(s.at(6.4f), 0);
}

TEST(RoadFaceFoot, AStopAtACarsSideIsItsDistanceNotHalfWay) {
  // A car's side at 7.5 m (0.5 and 1 m up), ground seen 14 m past the last road point: too far for E14 (and no
  // scratch for E27's interval), so the walk ends at the car. E15 gave half way, 6.75 m; the face gives 7.5 m.
  Scene s = one_column(road_to_6m_then({obstacle_at(7.5f, 0.5f), obstacle_at(7.5f, 1.0f),
                        road_at(20.0f)}));
  s.run(2);
  EXPECT_EQ(s.at(7.2f), 1);
  EXPECT_EQ(s.at(7.8f), 0);
}

}  // namespace
}  // namespace drivable::pipeline
