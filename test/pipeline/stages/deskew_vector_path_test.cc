// deskew_image's four-column path (deskew.h, the overload with `by_element`) against the one-column path: the same
// coordinates bit for bit on images whose width is not a multiple of four, with pixels without a return (0 and NaN
// ranges) and columns without any return, in two layers.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "pipeline/stages/deskew.h"
#include "test/support/random_range_image.h"

namespace drivable::pipeline {
namespace {

drivers::RangeImage random_image(int rows, int cols, int layers, unsigned seed) {
  return test::random_range_image(
      rows, cols, layers, seed,
      [](int col, float s) {
        return (col == 3 || s < 0.2f) ? 0.0f : s < 0.25f ? std::numeric_limits<float>::quiet_NaN() : 10.0f;
      },
      [](int col, std::size_t i) {
        return static_cast<uint32_t>(col) * 48'000u + static_cast<uint32_t>(i % 7u) * 1'000u;
      });
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(DeskewVectorPath, FourColumnsAtATimeMoveEveryReturnAsTheOneColumnPath) {
  MotionSamples motion;
  sample_motion(
      [](int64_t t) {
        const double sec = static_cast<double>(t) * 1e-9;
        return EgoPose{t, 12.0 * sec, 0.3 * sec, 0.01 * sec, 0.02 * std::sin(9.0 * sec), -0.01 * sec, 0.4 * sec, true};
      },
      0, 100'000'000, motion);
  for (const int cols : {1, 4, 13, 66}) {
    const drivers::RangeImage original = random_image(5, cols, 2, static_cast<unsigned>(cols));
    drivers::RangeImage one = original, four = original;
    std::vector<ColumnMotion> columns_one(static_cast<std::size_t>(cols)), columns_four(static_cast<std::size_t>(cols));
    std::vector<float> by_element(12 * static_cast<std::size_t>(cols));
    const int moved = deskew_image(motion, motion.pose[2], 0, one, columns_one);
    EXPECT_EQ(deskew_image(motion, motion.pose[2], 0, four, columns_four, by_element), moved);
    EXPECT_GT(moved, 0);
    EXPECT_TRUE(same_bits(one.x, four.x)) << cols;
    EXPECT_TRUE(same_bits(one.y, four.y)) << cols;
    EXPECT_TRUE(same_bits(one.z, four.z)) << cols;
    EXPECT_FALSE(same_bits(one.x, original.x)) << cols;  // the returns did move
  }
}

TEST(DeskewVectorPath, TooSmallScratchFallsBackToTheOneColumnPath) {
  MotionSamples motion;
  sample_motion([](int64_t t) { return EgoPose{t, 1e-8 * static_cast<double>(t), 0, 0, 0, 0, 0, true}; }, 0,
                100'000'000, motion);
  drivers::RangeImage one = random_image(3, 9, 1, 7), four = one;
  std::vector<ColumnMotion> columns(9);
  std::vector<float> small(11);
  EXPECT_EQ(deskew_image(motion, motion.pose[0], 0, four, columns, small), deskew_image(motion, motion.pose[0], 0, one, columns));
  EXPECT_TRUE(same_bits(one.x, four.x));
}

}  // namespace
}  // namespace drivable::pipeline
