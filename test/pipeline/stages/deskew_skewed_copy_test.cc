// deskew_image with the skewed copy (deskew.h, the overload with SkewedCopy and FrontSimd): for every kernel the
// moved coordinates are those of the definition (each column moved by the motion at its first return's firing time,
// motion_pose_at, one rigid transform per column), bit for bit, and the copy is layer 0 as it came in. Images with
// neighbouring columns that fire at the same time, columns without a return, NaN and 0 ranges, widths that are not
// multiples of 4 or 8, wider than one 64-column word and wider than the bit-set search handles.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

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
        return (col % 17 == 3 || s < 0.3f) ? 0.0f : s < 0.35f ? std::numeric_limits<float>::quiet_NaN() : 10.0f;
      },
      [](int col, std::size_t i) {
        // Pairs of columns fire together (the reuse of the last motion), rows a little apart.
        return static_cast<uint32_t>(col / 2) * 96'000u + static_cast<uint32_t>(i % 5u) * 1'000u;
      });
}

Eigen::Isometry3d matrix_of(const EgoPose& p) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translate(Eigen::Vector3d(p.x, p.y, p.z));
  m.rotate(Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p.pitch, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(p.roll, Eigen::Vector3d::UnitX()));
  return m;
}

// The definition of deskew.h, column by column: the first return in row order over all layers fixes the column's
// firing time; the vehicle pose then (motion_pose_at) seen from the reference pose moves every return of the column.
drivers::RangeImage reference_deskew(const MotionSamples& motion, const EgoPose& reference, int64_t start,
                                     const drivers::RangeImage& in, int& moved) {
  drivers::RangeImage out = in;
  const int planes = in.rows * in.layers;
  const Eigen::Isometry3d to_reference = matrix_of(reference).inverse();
  moved = 0;
  for (int c = 0; c < in.cols; ++c) {
    int first = -1;
    for (int r = 0; r < planes && first < 0; ++r) {
      if (in.range_m[static_cast<std::size_t>(r * in.cols + c)] > 0.0f) first = r * in.cols + c;
    }
    if (first < 0) continue;
    ++moved;
    const int64_t t = start + static_cast<int64_t>(in.time_offset_ns[static_cast<std::size_t>(first)]);
    const Eigen::Isometry3d m = to_reference * matrix_of(motion_pose_at(motion, t));
    float f[12];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) f[3 * i + j] = static_cast<float>(m.linear()(i, j));
      f[9 + i] = static_cast<float>(m.translation()(i));
    }
    for (int r = 0; r < planes; ++r) {
      const auto i = static_cast<std::size_t>(r * in.cols + c);
      if (!(in.range_m[i] > 0.0f)) continue;
      const float px = in.x[i], py = in.y[i], pz = in.z[i];
      out.x[i] = f[0] * px + f[1] * py + f[2] * pz + f[9];
      out.y[i] = f[3] * px + f[4] * py + f[5] * pz + f[10];
      out.z[i] = f[6] * px + f[7] * py + f[8] * pz + f[11];
    }
  }
  return out;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b, std::size_t n) {
  return a.size() >= n && b.size() >= n && std::memcmp(a.data(), b.data(), n * sizeof(float)) == 0;
}

std::vector<FrontSimd> kernels() {
  std::vector<FrontSimd> k{FrontSimd::kBaseline};
  if (front_avx2_available()) k.push_back(FrontSimd::kAvx2);
  return k;
}

MotionSamples turning_motion() {
  MotionSamples motion;
  sample_motion(
      [](int64_t t) {
        const double sec = static_cast<double>(t) * 1e-9;
        // Yaw across +-pi within the rotation: the angle steps wrap.
        return EgoPose{t, 12.0 * sec, 0.3 * sec, 0.01 * sec, 0.02 * std::sin(9.0 * sec), -0.01 * sec,
                       3.1 + 0.8 * sec, true};
      },
      0, 100'000'000, motion);
  return motion;
}

TEST(DeskewSkewedCopy, EveryKernelMovesAsTheDefinitionAndCopiesLayerZero) {
  const MotionSamples motion = turning_motion();
  for (const int cols : {1, 7, 13, 64, 66, 203, 4100}) {
    const int rows = cols > 1000 ? 2 : 5;
    const drivers::RangeImage original = random_image(rows, cols, 2, static_cast<unsigned>(cols));
    int want_moved = 0;
    const drivers::RangeImage want = reference_deskew(motion, motion.pose[2], 0, original, want_moved);
    ASSERT_GT(want_moved, 0);
    for (const FrontSimd simd : kernels()) {
      SCOPED_TRACE(testing::Message() << "cols " << cols << " kernel " << static_cast<int>(simd));
      drivers::RangeImage got = original;
      std::vector<ColumnMotion> columns(static_cast<std::size_t>(cols));
      std::vector<float> by_element(12 * static_cast<std::size_t>(cols));
      const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
      std::vector<float> sx(n, -1.0f), sy(n, -1.0f), sz(n, -1.0f);
      EXPECT_EQ(deskew_image(motion, motion.pose[2], 0, got, columns, by_element, SkewedCopy{sx, sy, sz}, simd),
                want_moved);
      EXPECT_TRUE(same_bits(got.x, want.x, got.x.size()));
      EXPECT_TRUE(same_bits(got.y, want.y, got.y.size()));
      EXPECT_TRUE(same_bits(got.z, want.z, got.z.size()));
      EXPECT_TRUE(same_bits(sx, original.x, n));
      EXPECT_TRUE(same_bits(sy, original.y, n));
      EXPECT_TRUE(same_bits(sz, original.z, n));
      EXPECT_FALSE(same_bits(got.x, original.x, got.x.size()));  // the returns did move
    }
  }
}

TEST(DeskewSkewedCopy, WithoutMotionNothingMovesButTheCopyIsWritten) {
  const drivers::RangeImage original = random_image(3, 21, 1, 5);
  drivers::RangeImage got = original;
  std::vector<ColumnMotion> columns(21);
  std::vector<float> by_element(12 * 21);
  std::vector<float> sx(63, -1.0f), sy(63, -1.0f), sz(63, -1.0f);
  MotionSamples none;
  none.count = 0;
  EXPECT_EQ(deskew_image(none, EgoPose{0, 0, 0, 0, 0, 0, 0, true}, 0, got, columns, by_element, SkewedCopy{sx, sy, sz},
                         front_simd_best()),
            0);
  EXPECT_TRUE(same_bits(got.x, original.x, 63));
  EXPECT_TRUE(same_bits(sx, original.x, 63));
  EXPECT_TRUE(same_bits(sz, original.z, 63));
}

TEST(DeskewSkewedCopy, TooSmallCopyIsNotWrittenAndTheScanStillMoves) {
  const MotionSamples motion = turning_motion();
  const drivers::RangeImage original = random_image(3, 21, 1, 9);
  drivers::RangeImage got = original;
  std::vector<ColumnMotion> columns(21);
  std::vector<float> by_element(12 * 21);
  std::vector<float> sx(62, -1.0f), sy(62, -1.0f), sz(62, -1.0f);  // one short
  int want_moved = 0;
  const drivers::RangeImage want = reference_deskew(motion, motion.pose[1], 0, original, want_moved);
  EXPECT_EQ(deskew_image(motion, motion.pose[1], 0, got, columns, by_element, SkewedCopy{sx, sy, sz}, FrontSimd::kAvx2),
            want_moved);
  EXPECT_TRUE(same_bits(got.x, want.x, 63));
  EXPECT_EQ(sx, std::vector<float>(62, -1.0f));
}

}  // namespace
}  // namespace drivable::pipeline
