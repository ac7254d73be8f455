// E23 (docs/perception.md): a ring that climbs a kerb face no longer joins the sidewalk to the road below it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/road_labelling.h"

namespace drivable::pipeline {
namespace {

struct Rings {
  int rows = 0, cols = 0;
  std::vector<float> x, y, z, r;
  std::vector<uint8_t> candidate;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
  // Every point 3 m beside the vehicle (within the anchor radius, off the corridor: only points within the anchor
  // band of z = 0 anchor a component); `range` is the range that mark_ring_ramps reads.
  void add(float height, bool is_candidate, float range = 5.0f) {
    x.push_back(0.0f);
    y.push_back(3.0f);
    z.push_back(height);
    r.push_back(range);
    candidate.push_back(is_candidate ? 1 : 0);
  }
};

TEST(RingRamps, MarkedWhereTheRingRisesOverFourColumns) {
  // One ring: flat at 0 up to column 4, then 0.01 m per column up to 0.06 at column 10, flat after.
  Rings m;
  m.rows = 1;
  m.cols = 14;
  for (int c = 0; c < m.cols; ++c) m.add(c <= 4 ? 0.0f : std::min(0.06f, 0.01f * static_cast<float>(c - 4)), true);
  std::vector<uint8_t> ramp(14, 7);
  mark_ring_ramps(m.view(), 1, 14, ramp);
  // |z[c + 2] - z[c - 2]| > 0.025: c = 5 (0.03 - 0), 6 .. 8 (0.04), 9 (0.06 - 0.03); c = 4 and 10 rise 0.02, c = 11
  // rises 0.01; the first and last two columns have no window.
  const uint8_t b = kRampBothWays;
  const std::vector<uint8_t> expected{0, 0, 0, 0, 0, b, b, b, b, b, 0, 0, 0, 0};
  EXPECT_EQ(ramp, expected);
  // A window end without a return marks nothing: column 9 ends the windows of 7 and 11.
  m.r[9] = 0.0f;
  mark_ring_ramps(m.view(), 1, 14, ramp);
  EXPECT_EQ(ramp[7], 0);
  EXPECT_EQ(ramp[8], b);
  // Past kRampBothWaysRangeM the same climb tightens only the links where it is the lower pixel.
  for (float& range : m.r) range = range > 0.0f ? kRampBothWaysRangeM + 1.0f : 0.0f;
  mark_ring_ramps(m.view(), 1, 14, ramp);
  EXPECT_EQ(ramp[8], kRampBelowOnly);
  EXPECT_EQ(ramp[4], 0);
}

// Two rings of 80 columns. The lower ring is road at z = 0 throughout. The upper one is road at 0 up to column
// face - 1, climbs a 0.15 m kerb face by 0.015 m per column over columns face .. face + 9 (the first five fail
// Eq. 9 at the face's foot and are no candidates), and is sidewalk at 0.15 m after.
Rings kerb(int face, float range) {
  Rings m;
  m.rows = 2;
  m.cols = 80;
  for (int c = 0; c < m.cols; ++c) m.add(0.0f, true, range);
  for (int c = 0; c < m.cols; ++c) {
    const float z = c < face ? 0.0f : std::min(0.15f, 0.015f * static_cast<float>(c - face + 1));
    m.add(z, c < face || c >= face + 5, range);
  }
  return m;
}

TEST(RingRamps, AKerbFaceNoLongerJoinsTheSidewalkToTheRoad) {
  // Faces in the scalar first 16 columns and in the 16-pixel SSE groups.
  for (const int face : {4, 40}) {
    const Rings m = kerb(face, 8.0f);
    const std::size_t n = m.candidate.size();
    std::vector<int32_t> parent(n), size(n);
    std::vector<uint8_t> road(n), ramp(n);
    const std::size_t sidewalk = 80 + static_cast<std::size_t>(face) + 20, face_pixel = 80 + static_cast<std::size_t>(face) + 5;
    // Without ramps the face pixel at 0.09 m links down to the road (within 0.1 m) and along the ring to the
    // sidewalk: one component, all road.
    keep_large_components(m.candidate, m.view(), kMaxLinkStepM, 2, 80, 10, ComponentAnchor{}, parent, size, road);
    EXPECT_EQ(road[sidewalk], 1) << face;
    EXPECT_EQ(road[face_pixel], 1) << face;
    mark_ring_ramps(m.view(), 2, 80, ramp);
    ASSERT_EQ(ramp[face_pixel], kRampBothWays) << face;
    keep_large_components(m.candidate, m.view(), kMaxLinkStepM, 2, 80, 10, ComponentAnchor{}, parent, size, road,
                          ramp);
    // The sidewalk's component has no point near z = 0 (no anchor) and is dropped; the road stays.
    EXPECT_EQ(road[sidewalk], 0) << face;
    EXPECT_EQ(road[face_pixel], 0) << face;
    EXPECT_EQ(road[10], 1) << face;
    EXPECT_EQ(road[80 + static_cast<std::size_t>(face) - 1], 1) << face;
  }
}

TEST(RingRamps, FarOutTheFootOfAFaceKeepsItsLinkFromTheRingBelow) {
  // The same kerb beyond kRampBothWaysRangeM: the face pixel (0.09 m) is the higher end of its link to the road
  // ring, which stays; sidewalk and road remain one component there.
  const Rings m = kerb(40, kRampBothWaysRangeM + 5.0f);
  const std::size_t n = m.candidate.size();
  std::vector<int32_t> parent(n), size(n);
  std::vector<uint8_t> road(n), ramp(n);
  mark_ring_ramps(m.view(), 2, 80, ramp);
  ASSERT_EQ(ramp[80 + 45], kRampBelowOnly);
  keep_large_components(m.candidate, m.view(), kMaxLinkStepM, 2, 80, 10, ComponentAnchor{}, parent, size, road, ramp);
  EXPECT_EQ(road[80 + 45], 1);
  EXPECT_EQ(road[80 + 60], 1);
}

TEST(RingRamps, EveryPixelAsTheHeadersRuleOnRandomRings) {
  // The rule of road_labelling.h, pixel by pixel, against mark_ring_ramps (whose rows run sixteen pixels at a time)
  // on rows of every length around the block size, with missing returns, NaN heights and ranges at the 20 m border.
  std::mt19937 rng(23);
  std::uniform_real_distribution<float> rise(-0.05f, 0.05f), range(0.0f, 2.0f * kRampBothWaysRangeM);
  std::uniform_int_distribution<int> kind(0, 19);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int marked = 0;
  for (const int cols : {1, 4, 5, 16, 19, 20, 21, 35, 36, 37, 100, 2048}) {
    const int rows = 3;
    const auto n = static_cast<std::size_t>(rows * cols);
    std::vector<float> x(n, 0.0f), y(n, 0.0f), z(n), r(n);
    float height = 0.0f;  // a ring that wanders up and down by up to 5 cm per column
    for (std::size_t i = 0; i < n; ++i) {
      const int k = kind(rng);
      height += rise(rng);
      z[i] = k == 0 ? nan : height;
      r[i] = k == 2 ? 0.0f : k == 3 ? -1.0f : k == 4 ? kRampBothWaysRangeM : k == 5 ? nan : range(rng);
    }
    std::vector<uint8_t> ramp(n, 9);
    mark_ring_ramps(PointsView{x, y, z, r}, rows, cols, ramp);
    for (int row = 0; row < rows; ++row) {
      for (int c = 0; c < cols; ++c) {
        const auto i = static_cast<std::size_t>(row * cols + c);
        uint8_t expected = 0;
        if (c >= static_cast<int>(kRampHalfSpan) && c + static_cast<int>(kRampHalfSpan) < cols) {
          const std::size_t a = i - kRampHalfSpan, e = i + kRampHalfSpan;
          if (r[a] > 0.0f && r[e] > 0.0f && !(std::fabs(z[e] - z[a]) <= kRampRiseM))
            expected = r[i] < kRampBothWaysRangeM ? kRampBothWays : kRampBelowOnly;
        }
        ASSERT_EQ(ramp[i], expected) << cols << " columns, row " << row << ", column " << c;
        marked += expected != 0 ? 1 : 0;
      }
    }
  }
  EXPECT_GT(marked, 100);
}

}  // namespace
}  // namespace drivable::pipeline
