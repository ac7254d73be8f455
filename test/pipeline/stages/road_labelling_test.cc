// Road labelling (Eqs. 8-9, components, road area) on synthetic beams with hand-computed results.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "pipeline/stages/road_labelling.h"
#include "test/support/diagonal_column.h"

namespace drivable::pipeline {
namespace {

struct Cloud {
  std::vector<float> x, y, z, r;
  void add(float px, float py, float pz, bool valid = true) {
    x.push_back(px);
    y.push_back(py);
    z.push_back(pz);
    r.push_back(valid ? 1.0f : 0.0f);
  }
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

constexpr float kPi = std::numbers::pi_v<float>;

// The road-area tests: four range-map columns pointing at 5, 95, 185, 275 degrees (bin centres of 10-degree bins).
std::pair<float, float> column_point(int k, float d) {
  const float a = (5.0f + 90.0f * static_cast<float>(k)) * kPi / 180.0f;
  return {d * std::cos(a), d * std::sin(a)};
}
// The area cell at distance d along column k.
uint8_t area_at(const std::vector<uint8_t>& area, const GridShape& g, int k, float d) {
  const auto [x, y] = column_point(k, d);
  return area[static_cast<std::size_t>(g.cell_of(x, y))];
}

// The road_area scenes of 5 rows x 4 columns (rows at 2, 4, 6, 8, 10 m, columns as column_point) over a 120 x 120
// grid of 0.2 m cells centred on the sensor, 10-degree bins, a 1 m blind circle.
struct FourColumnArea {
  GridShape g{120, 120, 0.2f, 60, 60};
  PolarLut lut;
  std::vector<float> scratch = std::vector<float>(72);
  std::vector<uint8_t> area = std::vector<uint8_t>(g.cells());

  FourColumnArea() { lut.build(g, 36); }
  void walk(const Cloud& c, const std::vector<uint8_t>& road, const std::vector<uint8_t>& label) {
    road_area(c.view(), road, 5, 4, lut, 1.0f, scratch, area, label);
  }
  [[nodiscard]] uint8_t at(int k, float d) const { return area_at(area, g, k, d); }
  // Column 0 reached its 10 m row; columns 1-3 stopped after their 2 m row.
  void expect_only_column_0_went_on() const {
    EXPECT_EQ(at(0, 9.8f), 1);
    for (int k = 1; k < 4; ++k) {
      EXPECT_EQ(at(k, 1.8f), 1) << k;
      EXPECT_EQ(at(k, 3.3f), 0) << k;  // half way to the stopping return at 4 m (E15)
    }
  }
};

TEST(RoadLabelling, FlatGroundSpacingFromTheBeamTable) {
  // h = 1.73 m, beam at -10 deg meets the ground at 1.73 / tan(10 deg) = 9.8113 m; one column of 2048 is
  // 2 pi / 2048 rad, so the spacing is 0.030101 m and S_dth = 1.75 x that = 0.052676 m.
  EXPECT_NEAR(flat_ground_distance(-10.0f, 1.73f, 200.0f), 9.8113f, 1e-3f);
  EXPECT_EQ(flat_ground_distance(1.0f, 1.73f, 200.0f), 200.0f);  // never meets the ground
  std::vector<float> elevation{-10.0f}, s(1);
  distance_thresholds(elevation, 2048, 1.73f, 0.0f, 1.75f, 200.0f, s);
  EXPECT_NEAR(s[0], 0.052676f, 1e-5f);
  // With a 5-degree tilt the beam may be at -5 deg on one side: 1.73 / tan(5 deg) = 19.774 m -> 0.10617 m.
  distance_thresholds(elevation, 2048, 1.73f, 5.0f, 1.75f, 200.0f, s);
  EXPECT_NEAR(s[0], 1.75f * 19.774f * 2.0f * kPi / 2048.0f, 1e-4f);
  // Blind circle: lowest beam -24.33 deg at 1.73 m -> 3.8268 m, plus 0.5 m margin.
  EXPECT_NEAR(blind_radius(-24.33f, 1.73f, 0.5f, 200.0f), 4.3268f, 1e-3f);
}

TEST(RoadLabelling, SmoothnessOfEquation9OnAStraightBeam) {
  // Points every 0.1 m along x: all gaps 0.1 (variance 0), every pair L_n, R_n collinear with p (angle pi).
  Cloud c;
  for (int k = 0; k < 9; ++k) c.add(0.1f * static_cast<float>(k), 0.0f, 0.0f);
  const std::vector<int32_t> left{3, 2, 1, 0}, right{5, 6, 7, 8};
  const Smoothness s = beam_smoothness(c.view(), 4, left, right);
  EXPECT_NEAR(s.s_d, 0.0f, 1e-6f);
  EXPECT_NEAR(s.s_a, 0.0f, 2e-3f);
}

TEST(RoadLabelling, SmoothnessOfEquation9AtACornerAndWithUnevenGaps) {
  Cloud c;
  // p at the origin, left points along -x at 1, 2, 4 (gaps 1, 2: variance 0.25, sd 0.5),
  // right points along +y at 1, 2, 3 (gaps 1, 1: variance 0): s_d = min = 0.
  // Every pair is at 90 degrees: s_a = pi - pi/2 = pi/2.
  c.add(0.0f, 0.0f, 0.0f);
  c.add(-1.0f, 0.0f, 0.0f);
  c.add(-2.0f, 0.0f, 0.0f);
  c.add(-4.0f, 0.0f, 0.0f);
  c.add(0.0f, 1.0f, 0.0f);
  c.add(0.0f, 2.0f, 0.0f);
  c.add(0.0f, 3.0f, 0.0f);
  Smoothness s = beam_smoothness(c.view(), 0, std::vector<int32_t>{1, 2, 3}, std::vector<int32_t>{4, 5, 6});
  EXPECT_NEAR(s.s_d, 0.0f, 1e-6f);
  EXPECT_NEAR(s.s_a, kPi / 2.0f, 2e-3f);
  // Right side with two points only (one gap) does not count: s_d is the left side's 0.5.
  s = beam_smoothness(c.view(), 0, std::vector<int32_t>{1, 2, 3}, std::vector<int32_t>{4, 5});
  EXPECT_NEAR(s.s_d, 0.5f, 1e-6f);
  // No right neighbour at all: no angle.
  s = beam_smoothness(c.view(), 0, std::vector<int32_t>{1, 2, 3}, std::vector<int32_t>{});
  EXPECT_TRUE(std::isinf(s.s_a));
}

// One beam ring of radius `radius` on flat ground (z = 0), `cols` columns; optional step of `step` m up for
// columns in [from, to).
void ring(Cloud& c, float radius, int cols, int from = 0, int to = 0, float step = 0.0f) {
  for (int k = 0; k < cols; ++k) {
    const float a = 2.0f * kPi * static_cast<float>(k) / static_cast<float>(cols);
    const bool up = k >= from && k < to;
    const float rr = up ? radius - 0.5f : radius;  // a raised surface is hit nearer
    c.add(rr * std::cos(a), rr * std::sin(a), up ? step : 0.0f);
  }
}

TEST(RoadLabelling, CandidatesOnFlatRingsAndNotAtAStep) {
  constexpr int kCols = 256;
  Cloud c;
  ring(c, 5.0f, kCols);
  ring(c, 6.0f, kCols, 100, 140, 0.3f);  // a raised block in the middle beam
  ring(c, 7.0f, kCols);
  std::vector<uint8_t> label(c.x.size(), static_cast<uint8_t>(PointLabel::kGround));
  std::vector<float> s_dth(3, 0.05f);
  std::vector<int32_t> index(3 * kCols), stride(3, 1);
  std::vector<float> gaps(2 * kCols);
  std::vector<uint8_t> cand(c.x.size());
  road_candidates(c.view(), label, 3, kCols, s_dth, stride, SmoothnessParams{}, index, gaps, cand);
  // Far from the block every pixel of the middle beam is a candidate; at the block's edges (the range jumps by
  // 0.5 m) it is not, and inside the block the slope to the beams below/above is far beyond 15 degrees.
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 20)], 1);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 200)], 1);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 100)], 0);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 139)], 0);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 120)], 0);
  // An obstacle neighbour (Eq. 8) removes a pixel: label the pixel to the left (row 1, column 20; 0.15 m away) an
  // obstacle; column 21 then has it as its left neighbour, column 19 as its right one.
  label[static_cast<std::size_t>(kCols + 20)] = static_cast<uint8_t>(PointLabel::kObstacle);
  road_candidates(c.view(), label, 3, kCols, s_dth, stride, SmoothnessParams{}, index, gaps, cand);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 21)], 0);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 19)], 0);
  EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 30)], 1);
}

TEST(RoadLabelling, AFarRangeMapNeighbourDoesNotTakePartInEquation8) {
  // The beam below (5 m) is 1 m away from the middle beam (6 m): an obstacle point there is not near the pixel
  // (docs/perception.md, choice 7a) and does not remove it; the same obstacle 0.2 m away (a beam at 5.8 m) does.
  constexpr int kCols = 256;
  for (const float below : {5.0f, 5.8f}) {
    Cloud c;
    ring(c, below, kCols);
    ring(c, 6.0f, kCols);
    ring(c, 7.0f, kCols);
    std::vector<uint8_t> label(c.x.size(), static_cast<uint8_t>(PointLabel::kGround));
    label[20] = static_cast<uint8_t>(PointLabel::kObstacle);
    std::vector<float> s_dth(3, 0.05f);
    std::vector<int32_t> index(3 * kCols), stride(3, 1);
    std::vector<float> gaps(2 * kCols);
    std::vector<uint8_t> cand(c.x.size());
    road_candidates(c.view(), label, 3, kCols, s_dth, stride, SmoothnessParams{}, index, gaps, cand);
    EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 20)], below < 5.5f ? 1 : 0) << "beam below at " << below;
    EXPECT_EQ(cand[static_cast<std::size_t>(kCols + 40)], 1);
  }
}

TEST(RoadLabelling, NeighbourStrideKeepsNeighboursApartOnDenseNearBeams) {
  // RS-Helios lowest beam, -53.7 deg at 1.8 m: ground at 1.8 / tan(53.7 deg) = 1.3246 m, one column of 1800 is
  // 4.624 mm, so 30 mm needs ceil(6.49) = 7 columns. A -10 deg beam at 1.73 m (30.1 mm per column of 2048) keeps 1;
  // an upward beam never meets the ground (the cap distance gives a wide spacing: stride 1).
  std::vector<float> elevation{-53.7f, -10.0f, 2.0f};
  std::vector<int32_t> stride(3);
  neighbour_strides(elevation, 1800, 1.8f, 0.0f, 0.03f, 200.0f, stride);
  EXPECT_EQ(stride[0], 7);
  neighbour_strides(elevation, 2048, 1.73f, 0.0f, 0.03f, 200.0f, stride);
  EXPECT_EQ(stride[1], 1);
  EXPECT_EQ(stride[2], 1);
  // A tilt brings one side nearer: -53.7 -+ 5 deg -> the steeper -58.7 deg meets the ground at 1.0954 m (3.82 mm).
  neighbour_strides(elevation, 1800, 1.8f, 5.0f, 0.03f, 200.0f, stride);
  EXPECT_EQ(stride[0], 8);
}

TEST(RoadLabelling, DenseNoisyNearBeamIsRoadWithTheStride) {
  // Three flat rings at 1.3, 1.4, 1.5 m with 1800 columns (4.5-5.2 mm apart) and range noise of about 1 cm
  // (uniform +-1.7 cm along the beam of a sensor 1.8 m up). With the nearest neighbours (stride 1) the directions
  // of Eq. 9 are noise; with neighbours >= 3 cm apart the middle ring is smooth.
  constexpr int kCols = 1800;
  Cloud c;
  uint32_t seed = 12345;
  const auto noise = [&seed]() {
    seed = seed * 1664525u + 1013904223u;
    return (static_cast<float>(seed >> 8) / 16777216.0f - 0.5f) * 0.034f;
  };
  for (float radius : {1.3f, 1.4f, 1.5f}) {
    const float range = std::hypot(radius, 1.8f);
    for (int k = 0; k < kCols; ++k) {
      const float a = 2.0f * kPi * static_cast<float>(k) / static_cast<float>(kCols);
      const float s = (range + noise()) / range;  // along the beam from the sensor at (0, 0, 1.8)
      c.add(s * radius * std::cos(a), s * radius * std::sin(a), 1.8f - s * 1.8f);
    }
  }
  std::vector<uint8_t> label(c.x.size(), static_cast<uint8_t>(PointLabel::kGround));
  std::vector<float> elevation{-54.16f, -52.13f, -50.19f}, s_dth(3);
  distance_thresholds(elevation, kCols, 1.8f, 0.0f, 1.75f, 200.0f, s_dth);
  std::vector<int32_t> index(3 * kCols), stride(3, 1);
  std::vector<float> gaps(2 * kCols);
  std::vector<uint8_t> cand(c.x.size());
  const auto middle = [&cand]() {
    int n = 0;
    for (int k = 0; k < kCols; ++k) n += cand[static_cast<std::size_t>(kCols + k)];
    return n;
  };
  road_candidates(c.view(), label, 3, kCols, s_dth, stride, SmoothnessParams{}, index, gaps, cand);
  const int nearest = middle();
  neighbour_strides(elevation, kCols, 1.8f, 0.0f, SmoothnessParams{}.min_neighbour_spacing_m, 200.0f, stride);
  ASSERT_GT(stride[1], 1);
  for (std::size_t r = 0; r < 3; ++r) s_dth[r] *= static_cast<float>(stride[r]);
  road_candidates(c.view(), label, 3, kCols, s_dth, stride, SmoothnessParams{}, index, gaps, cand);
  const int strided = middle();
  EXPECT_GE(strided, kCols * 95 / 100);
  EXPECT_GT(strided, nearest);
}

TEST(RoadLabelling, LargeComponentsAnchoredAtTheVehicleAreRoad) {
  // 2 rows x 10 columns. Component A = columns 0-2 and 8-9 of row 0 (joined across the wrap), 5 pixels, z = 0,
  // near the vehicle. Component B = columns 4-6 of both rows, 6 pixels, z = 0.4 (a raised area, above the corridor
  // allowance of 0.06 + 0.15 x 1.6 m). Row 1 columns 8-9 sit at z = 0.4 above A's z = 0:
  // the link step (0.1 m) keeps them apart, so they form a third component of 2 pixels.
  Cloud c;
  for (int r = 0; r < 2; ++r) {
    for (int k = 0; k < 10; ++k) {
      const bool raised = (k >= 4 && k <= 6) || (r == 1 && k >= 8);
      c.add(1.0f + 0.1f * static_cast<float>(k), 0.0f, raised ? 0.4f : 0.0f);
    }
  }
  std::vector<uint8_t> cand{1, 1, 1, 0, 1, 1, 1, 0, 1, 1,  //
                            0, 0, 0, 0, 1, 1, 1, 0, 1, 1};
  std::vector<int32_t> parent(20), size(20);
  std::vector<uint8_t> road(20);
  // min 5 pixels: A (5, anchored at z = 0) and B (6, not anchored) are large; only A is road.
  EXPECT_EQ(keep_large_components(cand, c.view(), 0.1f, 2, 10, 5, ComponentAnchor{}, parent, size, road), 5);
  EXPECT_EQ(road, (std::vector<uint8_t>{1, 1, 1, 0, 0, 0, 0, 0, 1, 1,  //
                                        0, 0, 0, 0, 0, 0, 0, 0, 0, 0}));
  // With no anchored large component (min 6), every large component is kept, as in the paper: B.
  EXPECT_EQ(keep_large_components(cand, c.view(), 0.1f, 2, 10, 6, ComponentAnchor{}, parent, size, road), 6);
  EXPECT_EQ(road[4], 1);
  EXPECT_EQ(road[14], 1);
  EXPECT_EQ(road[0], 0);
}

TEST(RoadLabelling, TheRoadAheadWinsOverFlatGroundBeside) {
  // Two flat components at z = 0, both within the anchor radius: A ahead of the vehicle (x 5-6 m, y 0), B beside
  // it (x 0-1 m, y 6 m: ground beyond a sidewalk that the blind circle hides). Only A is road; without A, B is.
  Cloud c;
  for (int k = 0; k < 10; ++k) c.add(5.0f + 0.1f * static_cast<float>(k), 0.0f, 0.0f);
  for (int k = 0; k < 10; ++k) c.add(0.1f * static_cast<float>(k), 6.0f, 0.0f);
  // A in columns 0-4 of row 0, B in columns 5-9 of row 1: no range-map link between them.
  std::vector<uint8_t> cand{1, 1, 1, 1, 1, 0, 0, 0, 0, 0,  //
                            0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
  std::vector<int32_t> parent(20), size(20);
  std::vector<uint8_t> road(20);
  ComponentAnchor anchor;
  anchor.radius_m = 10.0f;
  EXPECT_EQ(keep_large_components(cand, c.view(), 0.1f, 2, 10, 5, anchor, parent, size, road), 5);
  EXPECT_EQ(road[0], 1);
  EXPECT_EQ(road[15], 0);
  std::fill(cand.begin(), cand.begin() + 5, uint8_t{0});
  EXPECT_EQ(keep_large_components(cand, c.view(), 0.1f, 2, 10, 5, anchor, parent, size, road), 5);
  EXPECT_EQ(road[15], 1);
}

TEST(RoadLabelling, TheCorridorAnchorAllowsForTheBodyPitch) {
  // The body pitches 4.6 degrees over rough ground: the road 6 m ahead sits 0.48 m above z = 0, outside the 0.06 m
  // band, but inside band + 0.15 x 6 m = 0.96 m of the corridor ahead; the same ground beside the vehicle (y 6 m)
  // is outside every anchor, and a component 1.2 m up ahead (beyond the corridor's allowance) is too.
  Cloud c;
  for (int k = 0; k < 10; ++k) c.add(6.0f + 0.01f * static_cast<float>(k), 0.0f, 0.48f);
  for (int k = 0; k < 10; ++k) c.add(0.01f * static_cast<float>(k), 6.0f, 0.48f);
  for (int k = 0; k < 10; ++k) c.add(6.0f + 0.01f * static_cast<float>(k), 0.5f, 1.2f);
  // One component per row, in columns that do not touch the next row's: rows 0 and 2 in columns 0-4, row 1 in 5-9.
  std::vector<uint8_t> cand{1, 1, 1, 1, 1, 0, 0, 0, 0, 0,  //
                            0, 0, 0, 0, 0, 1, 1, 1, 1, 1,  //
                            1, 1, 1, 1, 1, 0, 0, 0, 0, 0};
  std::vector<int32_t> parent(30), size(30);
  std::vector<uint8_t> road(30);
  ComponentAnchor anchor;
  anchor.radius_m = 10.0f;
  EXPECT_EQ(keep_large_components(cand, c.view(), 0.1f, 3, 10, 5, anchor, parent, size, road), 5);
  EXPECT_EQ(road[0], 1);
  EXPECT_EQ(road[15], 0);
  EXPECT_EQ(road[20], 0);
}

TEST(RoadLabelling, RoadAreaFollowsEachColumnUntilTheFirstNonRoadReturn) {
  // 3 rows x 4 columns pointing at 5, 95, 185, 275 degrees (bin centres of 10-degree bins); rows at 2, 4, 6 m. Column 0: all road -> reach 6 m.
  // Column 1: road, not road, road -> reach 2 m, the area 3 m (E15). Columns 2-3: no road -> only the blind circle
  // (1 m).
  Cloud c;
  for (float d : {2.0f, 4.0f, 6.0f}) {
    for (int k = 0; k < 4; ++k) c.add(column_point(k, d).first, column_point(k, d).second, 0.0f);
  }
  const std::vector<uint8_t> road{1, 1, 0, 0,  //
                                  1, 0, 0, 0,  //
                                  1, 1, 0, 0};
  const GridShape g{80, 80, 0.2f, 40, 40};
  PolarLut lut;
  lut.build(g, 36);  // 10-degree bins
  std::vector<float> scratch(72);
  std::vector<uint8_t> area(g.cells());
  road_area(c.view(), road, 3, 4, lut, 1.0f, scratch, area);
  const auto at = [&](int k, float d) { return area_at(area, g, k, d); };
  EXPECT_EQ(at(0, 5.8f), 1);
  EXPECT_EQ(at(0, 6.5f), 0);
  EXPECT_EQ(at(1, 1.8f), 1);
  // E15: the edge is put half way between the last road point (2 m) and the return that ended the walk (4 m).
  EXPECT_EQ(at(1, 2.7f), 1);
  EXPECT_EQ(at(1, 3.3f), 0);
  EXPECT_EQ(at(2, 0.8f), 1);  // blind circle
  EXPECT_EQ(at(2, 1.5f), 0);
}

TEST(RoadLabelling, RoadAreaStepsOverShortRunsOfGroundThatIsNotRoad) {
  // 5 rows x 4 columns as above, rows at 2, 4, 6, 8, 10 m, all labelled ground except where noted.
  // Column 0: road, ground, road, road, road -> the one ground point is stepped over: reach 10 m.
  // Column 1: road, ground, ground, ground, road -> three in a row end the walk: reach 2 m.
  // Column 2: road, ground, road at z = 0.3 m (a step up beyond kMaxLinkStepM) -> reach 2 m.
  // Column 3: road, obstacle, road -> an obstacle ends the walk: reach 2 m. In each the area goes on half way to the
  // first return past the last road point (E15): 3 m.
  Cloud c;
  for (float d : {2.0f, 4.0f, 6.0f, 8.0f, 10.0f}) {
    for (int k = 0; k < 4; ++k) c.add(column_point(k, d).first, column_point(k, d).second, (k == 2 && d > 5.0f) ? 0.3f : 0.0f);
  }
  const std::vector<uint8_t> road{1, 1, 1, 1,  //
                                  0, 0, 0, 0,  //
                                  1, 0, 1, 1,  //
                                  1, 0, 1, 1,  //
                                  1, 1, 1, 1};
  constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround), kO = static_cast<uint8_t>(PointLabel::kObstacle);
  const std::vector<uint8_t> label{kG, kG, kG, kG,  //
                                   kG, kG, kG, kO,  //
                                   kG, kG, kG, kG,  //
                                   kG, kG, kG, kG,  //
                                   kG, kG, kG, kG};
  FourColumnArea a;
  a.walk(c, road, label);
  a.expect_only_column_0_went_on();
  // Without labels: the paper's walk, every column ends at its first non-road return.
  road_area(c.view(), road, 5, 4, a.lut, 1.0f, a.scratch, a.area);
  EXPECT_EQ(a.at(0, 3.3f), 0);
}

TEST(RoadLabelling, RoadAreaGoesOnPastAStandingObstacleToRoadAtTheRoadsHeight) {
  // E14. 5 rows x 4 columns, rows at 2, 4, 6, 8, 10 m; rows 1-2 are obstacle returns, the others road.
  // Column 0: a car (obstacle returns 1.0 and 1.2 m up), road beyond at z = 0 -> reach 10 m.
  // Column 1: a kerb face (0.12 m up, lower than kOccluderMinRiseM), road beyond -> reach 2 m.
  // Column 2: a ditch's wall (0.5 m down), road beyond -> reach 2 m.
  // Column 3: a car, but the ground beyond is 0.3 m higher (another level) -> the walk ends at the car's side, and
  // the area reaches it (E30, a standing face), 4 m.
  Cloud c;
  const float obstacle_z[4] = {1.0f, 0.12f, -0.5f, 1.0f};
  int row = 0;
  for (float d : {2.0f, 4.0f, 6.0f, 8.0f, 10.0f}) {
    for (int k = 0; k < 4; ++k) {
      float z = 0.0f;
      if (row == 1 || row == 2) z = obstacle_z[k] + (row == 2 && k == 0 ? 0.2f : 0.0f);
      if (row >= 3 && k == 3) z = 0.3f;
      c.add(column_point(k, d).first, column_point(k, d).second, z);
    }
    ++row;
  }
  const std::vector<uint8_t> road{1, 1, 1, 1,  //
                                  0, 0, 0, 0,  //
                                  0, 0, 0, 0,  //
                                  1, 1, 1, 1,  //
                                  1, 1, 1, 1};
  constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround), kO = static_cast<uint8_t>(PointLabel::kObstacle);
  const std::vector<uint8_t> label{kG, kG, kG, kG,  //
                                   kO, kO, kO, kO,  //
                                   kO, kO, kO, kO,  //
                                   kG, kG, kG, kG,  //
                                   kG, kG, kG, kG};
  FourColumnArea a;
  a.walk(c, road, label);
  EXPECT_EQ(a.at(0, 9.8f), 1);
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(a.at(k, 1.8f), 1) << k;
    EXPECT_EQ(a.at(k, 3.3f), 0) << k;  // half way to the stopping return at 4 m (E15)
  }
  EXPECT_EQ(a.at(3, 3.7f), 1);
  EXPECT_EQ(a.at(3, 4.3f), 0);
}

TEST(RoadLabelling, RoadAreaResumesPastAnOccluderOnlyWithinKOccludedGapM) {
  // E14's gap. One column straight ahead: road at 2 m, a box (obstacle returns 1.0 and 1.1 m up) at 4 and 4.5 m,
  // then road again and road 1 m further. Within kOccludedGapM of the last road point the walk resumes; further on
  // it stops at the box (and the area reaches the box's face, E30). E26 (docs/perception.md) tried 40 m; E27 goes
  // on past the box with the hidden interval left out, which needs a larger scratch than this test's.
  const GridShape g{400, 60, 0.2f, 10, 30};
  PolarLut lut;
  lut.build(g, 36);
  std::vector<float> scratch(72);
  std::vector<uint8_t> area(g.cells());
  constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround), kO = static_cast<uint8_t>(PointLabel::kObstacle);
  const std::vector<uint8_t> road{1, 0, 0, 1, 1}, label{kG, kO, kO, kG, kG};
  const auto reach = [&](float resume_x) {
    Cloud c;
    for (const auto& [x, z] : {std::pair{2.0f, 0.0f}, {4.0f, 1.0f}, {4.5f, 1.1f}, {resume_x, 0.0f}, {resume_x + 1.0f, 0.0f}})
      c.add(x, 0.0f, z);
    road_area(c.view(), road, 5, 1, lut, 1.0f, scratch, area, label);
    float far = 0.0f;
    for (float x = 0.1f; x < 75.0f; x += 0.2f)
      if (area[static_cast<std::size_t>(g.cell_of(x, 0.1f))]) far = x;
    return far;
  };
  EXPECT_NEAR(reach(2.0f + kOccludedGapM - 1.0f), 2.0f + kOccludedGapM, 0.25f);
  EXPECT_NEAR(reach(2.0f + kOccludedGapM + 1.0f), 4.0f, 0.25f);
}

// The grade-walk tests' grid: 22 m ahead of the sensor, 6 m to each side, 0.2 m cells, 10-degree bins, no step or
// obstacle cells until a test marks some.
struct GradeWalkScene : test::WalkGrid {
  GradeWalkScene() : WalkGrid(GridShape{120, 60, 0.2f, 10, 30}) {}
  RoadGradeWalk walk{grid, step, obstacle, kRoadMaxGrade, 2.5f, {}};
};

TEST(RoadLabelling, RoadAreaGoesOnUpAGradeInTheCorridorUntilAStep) {
  // One column straight ahead (x, y = 0): road at 2 and 4 m (z 0), then ground, not road, climbing 15 %: 6 m (0.3),
  // 8 m (0.6), 10 m (0.9) -> the walk reaches 10 m. Same with a step cell at 9 m: it ends at 8 m, and the area half
  // way to the 10 m return (E15), 9 m. Same with the last point 0.9 m above the one before (a wall foot, steeper
  // than the 20 % grade): 9 m too.
  GradeWalkScene s;
  constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround);
  const std::vector<uint8_t> road{1, 1, 0, 0, 0}, label(5, kG);
  const auto reach = [&](const Cloud& c) {
    road_area(c.view(), road, 5, 1, s.lut, 1.0f, s.scratch, s.area, label, &s.walk);
    float far = 0.0f;
    for (float x = 0.1f; x < 20.0f; x += 0.2f)
      if (s.area[static_cast<std::size_t>(s.grid.cell_of(x, 0.1f))]) far = x;
    return far;
  };
  Cloud grade;
  for (const auto& [x, z] : {std::pair{2.0f, 0.0f}, {4.0f, 0.0f}, {6.0f, 0.3f}, {8.0f, 0.6f}, {10.0f, 0.9f}})
    grade.add(x, 0.0f, z);
  EXPECT_NEAR(reach(grade), 10.0f, 0.25f);
  s.step[static_cast<std::size_t>(s.grid.cell_of(9.0f, 0.0f))] = 1;
  EXPECT_NEAR(reach(grade), 9.0f, 0.25f);
  s.step.assign(s.grid.cells(), 0);
  Cloud wall;
  for (const auto& [x, z] : {std::pair{2.0f, 0.0f}, {4.0f, 0.0f}, {6.0f, 0.3f}, {8.0f, 0.6f}, {10.0f, 1.5f}})
    wall.add(x, 0.0f, z);
  EXPECT_NEAR(reach(wall), 9.0f, 0.25f);
  // Without the grade walk the road ends with the road points (4 m; E15: 5 m); off the corridor the grade walk
  // stops too.
  road_area(grade.view(), road, 5, 1, s.lut, 1.0f, s.scratch, s.area, label);
  EXPECT_EQ(s.area[static_cast<std::size_t>(s.grid.cell_of(6.0f, 0.0f))], 0);
  Cloud aside;
  for (const auto& [x, z] : {std::pair{2.0f, 0.0f}, {4.0f, 0.0f}, {6.0f, 0.3f}, {8.0f, 0.6f}, {10.0f, 0.9f}})
    aside.add(x, 3.0f + 0.1f * x, z);
  road_area(aside.view(), road, 5, 1, s.lut, 1.0f, s.scratch, s.area, label, &s.walk);
  EXPECT_EQ(s.area[static_cast<std::size_t>(s.grid.cell_of(5.8f, 3.58f))], 0);
}

TEST(RoadLabelling, GradeProfileTakesTheCorridorsLowestGroundAndInterpolates) {
  // E29. Ground returns in the corridor (|y| <= 2.5 m) on a 15 % grade at x = 10, 12 and 16 m; at 12 m a sidewalk
  // return 0.15 m higher beside it (y 2.2) and an obstacle return lower (not ground); at 14 m a return outside the
  // corridor (y 4), lower. The profile holds the lowest ground return per bin, interpolates between samples up to
  // kGradeProfileMaxGapM on each side, and ends past the last sample (no extrapolation beyond kGradeProfileNearM).
  constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround), kO = static_cast<uint8_t>(PointLabel::kObstacle);
  Cloud c;
  std::vector<uint8_t> label;
  const auto add = [&](float x, float y, float z, uint8_t l) {
    c.add(x, y, z);
    label.push_back(l);
  };
  add(10.0f, 0.0f, 1.5f, kG);
  add(12.0f, 2.2f, 1.95f, kG);
  add(12.1f, -1.0f, 1.815f, kG);
  add(12.2f, 0.5f, 0.5f, kO);
  add(14.0f, 4.0f, 0.0f, kG);
  add(16.0f, 1.0f, 2.4f, kG);
  GradeProfile profile;
  profile.build(c.view(), label, 2.5f);
  float z = 0.0f;
  ASSERT_TRUE(profile.height_at(11.0f, z));
  EXPECT_NEAR(z, 1.5f + 0.15f * 1.0f, 0.01f);  // between 10 m and the road return at 12.1 m
  ASSERT_TRUE(profile.height_at(14.0f, z));
  EXPECT_NEAR(z, 2.1f, 0.01f);  // between 12.1 and 16 m: the return aside at 14 m takes no part
  ASSERT_TRUE(profile.height_at(16.3f, z));
  EXPECT_NEAR(z, 2.4f, 0.01f);  // within kGradeProfileNearM of the last sample
  EXPECT_FALSE(profile.height_at(17.0f, z));
  EXPECT_FALSE(profile.height_at(4.0f, z));  // more than kGradeProfileMaxGapM before the first sample
  // Samples 4.5 m apart are interpolated, 7 m apart (a ring missing in the corridor) not.
  Cloud far;
  far.add(10.0f, 0.0f, 0.0f);
  far.add(14.5f, 0.0f, 0.9f);
  profile.build(far.view(), std::vector<uint8_t>(2, kG), 2.5f);
  ASSERT_TRUE(profile.height_at(12.25f, z));
  EXPECT_NEAR(z, 0.45f, 0.01f);
  far.x[1] = 17.0f;
  profile.build(far.view(), std::vector<uint8_t>(2, kG), 2.5f);
  EXPECT_FALSE(profile.height_at(13.5f, z));
  ASSERT_TRUE(profile.height_at(16.8f, z));
  EXPECT_NEAR(z, 0.9f, 0.01f);
}

TEST(RoadLabelling, GradeWalkLeavesTheCorridorAtTheCorridorsGradeOnly) {
  // E29. Column 0 straight ahead: road at 2 and 4 m (z 0), then ground climbing 15 %: 6 (0.3), 8 (0.6), 10 (0.9),
  // 12 m (1.2). Column 1 at y = 0.3 x (16.7 degrees, its own 10-degree bin) sees the same grade; it leaves the
  // corridor (2.5 m) after x = 8 m. Its returns at the corridor's grade go on with the walk (reach 12.5 m); 0.15 m
  // above it (a sidewalk beside the road) they end it as before E29 (8 m, and E15 half way to the 10 m return).
  GradeWalkScene s;
  constexpr auto kG = static_cast<uint8_t>(PointLabel::kGround);
  const std::vector<uint8_t> road{1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0}, label(12, kG);
  const auto scene = [](float raise_aside) {
    Cloud c;
    for (const float x : {2.0f, 4.0f, 6.0f, 8.0f, 10.0f, 12.0f}) {
      const float z = std::max(0.0f, 0.15f * (x - 4.0f));
      c.add(x, 0.0f, z);
      c.add(x, 0.3f * x, z + (0.3f * x > 2.5f ? raise_aside : 0.0f));
    }
    return c;
  };
  const auto at = [&](float x) { return s.area[static_cast<std::size_t>(s.grid.cell_of(x, 0.3f * x))]; };
  const Cloud grade = scene(0.0f);
  road_area(grade.view(), road, 6, 2, s.lut, 1.0f, s.scratch, s.area, label, &s.walk);
  EXPECT_EQ(at(11.5f), 1);
  EXPECT_EQ(s.area[static_cast<std::size_t>(s.grid.cell_of(11.5f, 0.1f))], 1);
  const Cloud sidewalk = scene(0.15f);
  road_area(sidewalk.view(), road, 6, 2, s.lut, 1.0f, s.scratch, s.area, label, &s.walk);
  EXPECT_EQ(at(8.5f), 1);
  EXPECT_EQ(at(10.0f), 0);
  EXPECT_EQ(s.area[static_cast<std::size_t>(s.grid.cell_of(11.5f, 0.1f))], 1);  // the corridor's own column goes on
  // The lowest returns of the cells on the way (other rings, other columns): a cell between the 8 and 10 m returns
  // whose lowest return stands 0.15 m above the grade (a sidewalk no step cell marks) ends the walk at 8 m; at the
  // grade it does not.
  std::vector<float> min_z(s.grid.cells(), std::numeric_limits<float>::infinity());
  RoadGradeWalk checked = s.walk;
  checked.cell_min_z = min_z;
  const auto way = static_cast<std::size_t>(s.grid.cell_of(9.0f, 2.7f));
  min_z[way] = 0.75f + 0.15f;
  road_area(grade.view(), road, 6, 2, s.lut, 1.0f, s.scratch, s.area, label, &checked);
  EXPECT_EQ(at(11.5f), 0);
  EXPECT_EQ(at(8.5f), 1);
  min_z[way] = 0.75f;
  road_area(grade.view(), road, 6, 2, s.lut, 1.0f, s.scratch, s.area, label, &checked);
  EXPECT_EQ(at(11.5f), 1);
}

// E28: a road point past a kerb ends the walk. One column at 45 degrees (off the corridor beyond 3.5 m), road points
// at 2-8 m on the road (z 0), then the sidewalk at 10 and 12 m 0.12 m up, road too (the component holds it).
class KerbWalk : public ::testing::Test, public test::WalkGrid {
 protected:
  KerbWalk() : WalkGrid(200) {}
  float reach(const std::vector<test::ColumnReturn>& column) {
    const test::DiagonalColumn c(column, grid);
    const RoadGradeWalk walk{grid, step, obstacle, kRoadMaxGrade, 2.5f, {}};
    road_area(c.view(), c.road, c.rows(), 1, lut, 1.0f, scratch, area, c.label, &walk);
    return test::diagonal_reach(area, grid, 19.0f);
  }
  void mark(std::vector<uint8_t>& layer, float d) {
    layer[static_cast<std::size_t>(grid.cell_of(d * std::sqrt(0.5f), d * std::sqrt(0.5f)))] = 1;
  }
  static std::vector<test::ColumnReturn> sidewalk() {
    return {{2, 0, 1, 0}, {4, 0, 1, 0}, {6, 0, 1, 0}, {8, 0, 1, 0}, {10, 0.12f, 1, 0}, {12, 0.12f, 1, 0}};
  }
};

TEST_F(KerbWalk, ARoadPointOnTheSidewalkPastAStepEndsTheWalk) {
  // Without a step cell nothing tells the sidewalk from the road: the walk takes it (12 m).
  EXPECT_NEAR(reach(sidewalk()), 12.0f, 0.3f);
  // The kerb's step cell at 9 m: the walk ends at 8 m and the area half way to the sidewalk return (E15), 9 m.
  mark(step, 9.0f);
  EXPECT_NEAR(reach(sidewalk()), 9.0f, 0.3f);
  // The road going on at the road's height past the same step cell (a speckle of the step layer): no kerb.
  EXPECT_NEAR(reach({{2, 0, 1, 0}, {4, 0, 1, 0}, {6, 0, 1, 0}, {8, 0, 1, 0}, {10, 0.02f, 1, 0}, {12, 0, 1, 0}}),
              12.0f, 0.3f);
}

TEST_F(KerbWalk, AGradeAcrossAStepCellGoesOn) {
  // A 6 % grade from 4 m on (z = 0.06 (d - 4)): the point at 10 m is 0.36 m up, where the grade from 6 to 8 m puts
  // it, so the step cell at 9 m does not end the walk. The same 0.36 m after a flat column ends it.
  mark(step, 9.0f);
  EXPECT_NEAR(reach({{2, 0, 1, 0}, {4, 0, 1, 0}, {6, 0.12f, 1, 0}, {8, 0.24f, 1, 0}, {10, 0.36f, 1, 0},
                     {12, 0.48f, 1, 0}}),
              12.0f, 0.3f);
  EXPECT_NEAR(reach({{2, 0, 1, 0}, {4, 0, 1, 0}, {6, 0, 1, 0}, {8, 0, 1, 0}, {10, 0.36f, 1, 0}, {12, 0.48f, 1, 0}}),
              9.0f, 0.3f);
}

TEST(RoadLabelling, WalkSlopeAndKerbTest) {
  // The grade from two walk points: clamped to kRoadMaxGrade, 0 when they lie closer than kKerbSlopeMinRunM.
  EXPECT_NEAR(walk_slope({0, 0, 0}, {2, 0, 0.1f}), 0.05f, 1e-6f);
  EXPECT_NEAR(walk_slope({0, 0, 0}, {1, 0, 0.5f}), kRoadMaxGrade, 1e-6f);
  EXPECT_EQ(walk_slope({0, 0, 0}, {0.3f, 0, 0.05f}), 0.0f);
  const GridShape g{100, 100, 0.2f, 50, 50};  // 20 m square, sensor at the centre
  std::vector<uint8_t> step(g.cells(), 0), obstacle(g.cells(), 0);
  const RoadGradeWalk walk{g, step, obstacle, kRoadMaxGrade, 2.5f, {}};
  // A kerb along y = 3.5 m (a row of step cells): the sidewalk point at (6, 4, 0.12) from the road point at (4, 3, 0).
  const auto kerb = [&](std::vector<uint8_t>& layer) {
    for (float x = 0.05f; x < 10.0f; x += 0.1f) layer[static_cast<std::size_t>(g.cell_of(x, 3.5f))] = 1;
  };
  kerb(step);
  EXPECT_TRUE(walk_meets_kerb(walk, {4, 3, 0}, 0.0f, {6, 4, 0.12f}));
  EXPECT_FALSE(walk_meets_kerb(walk, {4, 3, 0}, 0.0f, {6, 4, 0.02f}));    // within kKerbResidualM of the road
  EXPECT_FALSE(walk_meets_kerb(walk, {4, 3, 0}, 0.06f, {6, 4, 0.12f}));   // on the grade (0.134 predicted)
  EXPECT_FALSE(walk_meets_kerb(walk, {4, 1, 0}, 0.0f, {6, 2, 0.12f}));    // in the corridor
  step.assign(g.cells(), 0);
  EXPECT_FALSE(walk_meets_kerb(walk, {4, 3, 0}, 0.0f, {6, 4, 0.12f}));    // no step on the line
  kerb(obstacle);
  EXPECT_FALSE(walk_meets_kerb(walk, {4, 3, 0}, 0.0f, {6, 4, 0.12f}));    // an obstacle's cells are no kerb
}

// GradeProfile's reading as a plain search: the lowest ground return per bin, and for height_at the known samples
// within the window of kGradeProfileMaxGapM around x, compared with build (four pixels at a time) and height_at
// (the nearest known bins looked up) on random clouds.
TEST(RoadLabelling, GradeProfileEqualsAPlainSearchOnRandomClouds) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<float> along(-140.0f, 140.0f), across(-2.0f, 2.0f), height(-1.0f, 1.0f);
  std::uniform_int_distribution<int> kind(0, 9);
  int interpolated = 0, missing = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const std::size_t n = 50 + static_cast<std::size_t>(trial) * 7;  // sparse to dense, odd sizes
    std::vector<float> x(n), y(n), z(n), r(n);
    std::vector<uint8_t> label(n);
    for (std::size_t i = 0; i < n; ++i) {
      x[i] = trial % 2 ? along(rng) : 0.1f * along(rng);
      y[i] = across(rng), z[i] = height(rng), r[i] = kind(rng) == 0 ? 0.0f : 5.0f;
      label[i] = static_cast<uint8_t>(kind(rng) < 7 ? PointLabel::kGround : PointLabel::kObstacle);
    }
    GradeProfile profile;
    profile.build(PointsView{x, y, z, r}, label, 1.0f);
    std::vector<int> known(kGradeProfileBins, 0);
    std::vector<float> px(kGradeProfileBins), pz(kGradeProfileBins);
    for (std::size_t i = 0; i < n; ++i) {
      if (label[i] != static_cast<uint8_t>(PointLabel::kGround) || !(r[i] > 0.0f) || !(std::abs(y[i]) <= 1.0f)) continue;
      const float fb = std::floor(x[i] / kGradeProfileBinM) + static_cast<float>(kGradeProfileBins / 2);
      if (!(fb >= 0.0f && fb < static_cast<float>(kGradeProfileBins))) continue;
      const auto b = static_cast<std::size_t>(fb);
      if (!known[b] || z[i] < pz[b]) known[b] = 1, px[b] = x[i], pz[b] = z[i];
    }
    for (std::size_t b = 0; b < known.size(); ++b) {
      ASSERT_EQ(profile.known[b] != 0, known[b] != 0) << b;
      if (known[b]) {
        ASSERT_EQ(profile.z[b], pz[b]) << b;
      }
    }
    for (int q = 0; q < 200; ++q) {
      const float qx = trial % 2 ? along(rng) : 0.1f * along(rng);
      const float fb = std::floor(qx / kGradeProfileBinM) + static_cast<float>(kGradeProfileBins / 2);
      const int b = static_cast<int>(fb);
      int lo = -1, hi = -1;
      for (int k = std::max(0, b - 10); k <= std::min(kGradeProfileBins - 1, b + 10); ++k) {
        const auto uk = static_cast<std::size_t>(k);
        if (!known[uk]) continue;
        if (px[uk] <= qx && qx - px[uk] <= kGradeProfileMaxGapM && (lo < 0 || px[uk] > px[static_cast<std::size_t>(lo)])) lo = k;
        if (px[uk] >= qx && px[uk] - qx <= kGradeProfileMaxGapM && (hi < 0 || px[uk] < px[static_cast<std::size_t>(hi)])) hi = k;
      }
      bool expected_known = false;
      float expected = 0.0f;
      if (lo >= 0 && hi >= 0 && px[static_cast<std::size_t>(hi)] - px[static_cast<std::size_t>(lo)] <= kGradeProfileMaxGapM) {
        const float x0 = px[static_cast<std::size_t>(lo)], x1 = px[static_cast<std::size_t>(hi)];
        const float z0 = pz[static_cast<std::size_t>(lo)], z1 = pz[static_cast<std::size_t>(hi)];
        expected = x1 > x0 ? z0 + (z1 - z0) * (qx - x0) / (x1 - x0) : std::min(z0, z1);
        expected_known = true;
        ++interpolated;
      } else {
        int near = lo >= 0 ? lo : hi;
        if (lo >= 0 && hi >= 0 && px[static_cast<std::size_t>(hi)] - qx < qx - px[static_cast<std::size_t>(lo)]) near = hi;
        if (near >= 0 && std::abs(px[static_cast<std::size_t>(near)] - qx) <= kGradeProfileNearM) {
          expected = pz[static_cast<std::size_t>(near)];
          expected_known = true;
        }
      }
      missing += expected_known ? 0 : 1;
      float got = -99.0f;
      ASSERT_EQ(profile.height_at(qx, got), expected_known) << "trial " << trial << ", x " << qx;
      if (expected_known) {
        ASSERT_EQ(got, expected) << "trial " << trial << ", x " << qx;
      }
    }
  }
  EXPECT_GT(interpolated, 100);
  EXPECT_GT(missing, 100);
}

}  // namespace
}  // namespace drivable::pipeline
