// road_candidates (Eqs. 8-9) against a per-pixel reference written from the header's contract
// (road_candidates_reference.h: the neighbours searched column by column, s_d / s_a from beam_smoothness). The
// scenes mix full ground rows (the eight-pixel runs of road_candidates.cc), holes, obstacle labels and strides 1-3,
// so both of its paths are compared with the reference on every pixel.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <span>
#include <vector>

#include "pipeline/stages/road_candidates.h"
#include "test/pipeline/stages/road_candidates_reference.h"

namespace drivable::pipeline {
namespace {

struct Image {
  int rows = 0, cols = 0;
  std::vector<float> x, y, z, r;
  std::vector<uint8_t> label;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

constexpr auto kGround = static_cast<uint8_t>(PointLabel::kGround);
constexpr auto kObstacle = static_cast<uint8_t>(PointLabel::kObstacle);
constexpr auto kNone = static_cast<uint8_t>(PointLabel::kNone);

// Rings of flat, slightly noisy ground (2 cm), with a raised block and random labels; rows listed in `full` are
// all ground.
Image make_image(int rows, int cols, unsigned seed, const std::vector<int>& full) {
  Image im;
  im.rows = rows;
  im.cols = cols;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> noise(-0.01f, 0.01f), u(0.0f, 1.0f);
  for (int row = 0; row < rows; ++row) {
    // Rows alternately 0.2 m and 0.7 m apart: an obstacle in the next row is then inside or outside the 0.3 m
    // reach of Eq. 8 (kEq8ReachM).
    const float radius = 4.0f + 0.45f * static_cast<float>(row) - (row % 2 == 1 ? 0.25f : 0.0f);
    const bool all_ground = std::find(full.begin(), full.end(), row) != full.end();
    for (int c = 0; c < cols; ++c) {
      const float a = 2.0f * std::numbers::pi_v<float> * static_cast<float>(c) / static_cast<float>(cols);
      const bool block = c >= cols / 3 && c < cols / 3 + 9;
      const float rr = radius + noise(rng) + (block ? -0.3f : 0.0f);
      im.x.push_back(rr * std::cos(a));
      im.y.push_back(rr * std::sin(a));
      im.z.push_back(noise(rng) + (block ? 0.25f : 0.0f));
      im.r.push_back(rr);
      const float p = u(rng);
      im.label.push_back(all_ground ? kGround : (p < 0.85f ? kGround : (p < 0.93f ? kObstacle : kNone)));
    }
  }
  return im;
}

// The contract of road_candidates, pixel by pixel.
std::vector<uint8_t> reference(const Image& im, std::span<const float> s_dth, std::span<const int32_t> stride,
                               const SmoothnessParams& params) {
  return test::reference_road_candidates(im.view(), im.label, im.rows, im.cols, s_dth, stride, params);
}

void expect_same_as_reference(const Image& im, const std::vector<float>& s_dth, const std::vector<int32_t>& stride,
                              const SmoothnessParams& params) {
  std::vector<int32_t> index(3 * static_cast<std::size_t>(im.cols));
  std::vector<float> gaps(2 * static_cast<std::size_t>(im.cols));
  std::vector<uint8_t> cand(im.label.size(), 7);
  const int count = road_candidates(im.view(), im.label, im.rows, im.cols, s_dth, stride, params, index, gaps, cand);
  const std::vector<uint8_t> expected = reference(im, s_dth, stride, params);
  int expected_count = 0;
  for (std::size_t i = 0; i < cand.size(); ++i) {
    EXPECT_EQ(cand[i], expected[i]) << "row " << i / static_cast<std::size_t>(im.cols) << " col "
                                    << i % static_cast<std::size_t>(im.cols);
    expected_count += expected[i];
  }
  EXPECT_EQ(count, expected_count);
  // Neither all nor none: the thresholds cut through the scene, so the comparison means something.
  EXPECT_GT(expected_count, static_cast<int>(cand.size()) / 10);
  EXPECT_LT(expected_count, static_cast<int>(cand.size()) * 9 / 10);
}

TEST(RoadCandidatesFastPaths, SameAsThePerPixelContractWithStrideOne) {
  const Image im = make_image(6, 200, 1, {1, 2, 4});
  const std::vector<float> s_dth(6, 0.006f);  // near the spread of the noisy gaps: some pass, some fail
  const std::vector<int32_t> stride(6, 1);
  expect_same_as_reference(im, s_dth, stride, SmoothnessParams{});
}

TEST(RoadCandidatesFastPaths, SameAsThePerPixelContractWithStridesAndOtherWindows) {
  const Image im = make_image(6, 240, 2, {0, 2, 3, 5});
  const std::vector<float> s_dth{0.012f, 0.010f, 0.015f, 0.012f, 0.02f, 0.015f};
  const std::vector<int32_t> stride{2, 3, 1, 2, 3, 1};
  SmoothnessParams params;
  expect_same_as_reference(im, s_dth, stride, params);
  params.neighbours = 4;
  params.angle_threshold_rad = 0.3f;
  expect_same_as_reference(im, s_dth, stride, params);
}

TEST(RoadCandidatesRows, TwoRangesOfRowsGiveTheWholeMapsCandidates) {
  const Image im = make_image(7, 200, 3, {1, 2, 5});
  const std::vector<float> s_dth{0.006f, 0.012f, 0.006f, 0.010f, 0.006f, 0.012f, 0.006f};
  const std::vector<int32_t> stride{1, 2, 1, 3, 1, 2, 1};
  const SmoothnessParams params;
  std::vector<int32_t> index(3 * static_cast<std::size_t>(im.cols));
  std::vector<float> gaps(2 * static_cast<std::size_t>(im.cols));
  std::vector<uint8_t> whole(im.label.size(), 7);
  const int total = road_candidates(im.view(), im.label, im.rows, im.cols, s_dth, stride, params, index, gaps, whole);
  ASSERT_GT(total, 0);
  for (int split = 0; split <= im.rows; ++split) {
    std::vector<uint8_t> parts(im.label.size(), 7);
    // The second range first, with its own scratch: the order and the scratch do not matter.
    std::vector<int32_t> index2(index.size());
    std::vector<float> gaps2(gaps.size());
    const int upper = road_candidates_rows(im.view(), im.label, im.rows, im.cols, s_dth, stride, params, split,
                                           im.rows, index2, gaps2, parts);
    const int lower =
        road_candidates_rows(im.view(), im.label, im.rows, im.cols, s_dth, stride, params, 0, split, index, gaps, parts);
    EXPECT_EQ(parts, whole) << "split at row " << split;
    EXPECT_EQ(lower + upper, total) << "split at row " << split;
  }
  // A range leaves the other rows' bytes alone.
  std::vector<uint8_t> one(im.label.size(), 7);
  road_candidates_rows(im.view(), im.label, im.rows, im.cols, s_dth, stride, params, 2, 3, index, gaps, one);
  const auto cols = static_cast<std::size_t>(im.cols);
  for (std::size_t i = 0; i < one.size(); ++i) {
    if (i / cols == 2) {
      EXPECT_EQ(one[i], whole[i]) << i;
    } else {
      EXPECT_EQ(one[i], 7) << i;
    }
  }
}

}  // namespace
}  // namespace drivable::pipeline
