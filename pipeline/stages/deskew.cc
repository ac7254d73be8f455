#include "pipeline/stages/deskew.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(DRIVABLE_FRONT_AVX2)
#include <immintrin.h>
#endif

namespace drivable::pipeline {
namespace {

Eigen::Isometry3d to_matrix(const EgoPose& p) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  m.translate(Eigen::Vector3d(p.x, p.y, p.z));
  m.rotate(Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p.pitch, Eigen::Vector3d::UnitY()) *
           Eigen::AngleAxisd(p.roll, Eigen::Vector3d::UnitX()));
  return m;
}

// Where time_ns falls among samples[0..last] (last >= 0): clamped to the first or last sample (`clamped` set), else
// between samples k and k + 1 at fraction u. The one search of motion_pose_at and pose_at.
struct SampleSpan {
  const EgoPose* clamped = nullptr;
  std::size_t k = 0;
  double u = 0.0;
};

SampleSpan find_span(const std::array<EgoPose, kMotionSamples>& s, std::size_t last, int64_t time_ns) noexcept {
  if (time_ns <= s[0].time_ns) return SampleSpan{&s[0], 0, 0.0};
  if (time_ns >= s[last].time_ns) return SampleSpan{&s[last], 0, 0.0};
  std::size_t k = 0;
  while (k + 1 < last && s[k + 1].time_ns <= time_ns) ++k;
  const double span = static_cast<double>(s[k + 1].time_ns - s[k].time_ns);
  const double u = span > 0.0 ? static_cast<double>(time_ns - s[k].time_ns) / span : 0.0;
  return SampleSpan{nullptr, k, u};
}

double lerp(double x, double y, double u) noexcept { return x + (y - x) * u; }

}  // namespace

EgoPose motion_pose_at(const MotionSamples& motion, int64_t time_ns) noexcept {
  if (motion.count <= 0) return EgoPose{};
  const SampleSpan at = find_span(motion.pose, static_cast<std::size_t>(motion.count - 1), time_ns);
  if (at.clamped != nullptr) return *at.clamped;
  const EgoPose& a = motion.pose[at.k];
  const EgoPose& b = motion.pose[at.k + 1];
  const double u = at.u;
  const auto lerp_angle = [u](double x, double y) { return x + std::remainder(y - x, 2.0 * std::numbers::pi) * u; };
  return EgoPose{time_ns,
                 lerp(a.x, b.x, u),
                 lerp(a.y, b.y, u),
                 lerp(a.z, b.z, u),
                 lerp_angle(a.roll, b.roll),
                 lerp_angle(a.pitch, b.pitch),
                 lerp_angle(a.yaw, b.yaw),
                 true};
}

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// remainder(b - a, 2 pi) of the roll, pitch and yaw of every pair of neighbouring samples: motion_pose_at computes
// them on every call, column_motions once per scan (same arguments, so the same values).
struct AngleSteps {
  std::array<std::array<double, 3>, kMotionSamples> d{};
};

AngleSteps angle_steps(const MotionSamples& motion) noexcept {
  AngleSteps steps;
  const int count = std::min(motion.count, kMotionSamples);
  for (int k = 0; k + 1 < count; ++k) {
    const EgoPose& a = motion.pose[static_cast<std::size_t>(k)];
    const EgoPose& b = motion.pose[static_cast<std::size_t>(k + 1)];
    steps.d[static_cast<std::size_t>(k)] = {std::remainder(b.roll - a.roll, kTwoPi),
                                            std::remainder(b.pitch - a.pitch, kTwoPi),
                                            std::remainder(b.yaw - a.yaw, kTwoPi)};
  }
  return steps;
}

// motion_pose_at (count > 0) with the angle steps taken from `steps`: the same operations on the same values.
EgoPose pose_at(const MotionSamples& motion, const AngleSteps& steps, int64_t time_ns) noexcept {
  const auto last = static_cast<std::size_t>(std::min(motion.count, kMotionSamples) - 1);
  const SampleSpan at = find_span(motion.pose, last, time_ns);
  if (at.clamped != nullptr) return *at.clamped;
  const EgoPose& a = motion.pose[at.k];
  const EgoPose& b = motion.pose[at.k + 1];
  const double u = at.u;
  const auto& d = steps.d[at.k];
  return EgoPose{time_ns,         lerp(a.x, b.x, u), lerp(a.y, b.y, u), lerp(a.z, b.z, u),
                 a.roll + d[0] * u, a.pitch + d[1] * u, a.yaw + d[2] * u, true};
}

// Bit c of the result: range[c] > 0 (false for NaN), for c < n <= 64.
uint64_t returns_mask(const float* range, std::size_t n) noexcept {
  uint64_t bits = 0;
  std::size_t c = 0;
#if defined(__SSE2__)
  const __m128 zero = _mm_setzero_ps();
  for (; c + 4 <= n; c += 4)
    bits |= static_cast<uint64_t>(_mm_movemask_ps(_mm_cmpgt_ps(_mm_loadu_ps(range + c), zero))) << c;
#endif
  for (; c < n; ++c) {
    if (range[c] > 0.0f) bits |= uint64_t{1} << c;
  }
  return bits;
}

// Widest image the bit-set search of column_motions handles (64 words on the stack); wider ones take the plain walk.
constexpr std::size_t kMaxMaskColumns = 4096;

// The motion of every column with a return (the first loop of deskew_image). Returns the columns with a return.
int column_motions(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                   const drivers::RangeImage& image, std::span<ColumnMotion> columns) noexcept {
  const Eigen::Isometry3d to_reference = to_matrix(reference).inverse();
  const AngleSteps steps = angle_steps(motion);
  const auto rows = static_cast<std::size_t>(image.rows), cols = static_cast<std::size_t>(image.cols);
  const std::size_t planes = rows * static_cast<std::size_t>(image.layers);
  for (std::size_t c = 0; c < cols; ++c) columns[c].has_return = false;
  // Neighbouring columns often fire their first return at the same time: their motion is then the one just made.
  int64_t last_t = 0;
  const ColumnMotion* last = nullptr;
  const auto take = [&](std::size_t c, std::size_t pixel) noexcept {
    const int64_t t = start_time_ns + static_cast<int64_t>(image.time_offset_ns[pixel]);
    auto& out = columns[c].m;
    if (last != nullptr && t == last_t) {
      out = last->m;
    } else {
      const Eigen::Isometry3d m = to_reference * to_matrix(pose_at(motion, steps, t));
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) out[static_cast<std::size_t>(3 * i + j)] = static_cast<float>(m.linear()(i, j));
        out[static_cast<std::size_t>(9 + i)] = static_cast<float>(m.translation()(i));
      }
      last_t = t;
      last = &columns[c];
    }
    columns[c].has_return = true;
  };
  int moved = 0;
  // Row order everywhere: the image is row-major, a column walk would miss the cache on every pixel.
  if (cols > kMaxMaskColumns) {
    for (std::size_t r = 0; r < planes && moved < image.cols; ++r) {
      const std::size_t base = r * cols;
      for (std::size_t c = 0; c < cols; ++c) {
        if (columns[c].has_return || !(image.range_m[base + c] > 0.0f)) continue;
        take(c, base + c);
        ++moved;
      }
    }
    return moved;
  }
  // The columns still without a return, 64 to a word: a row then costs a few vector compares per open word, and
  // words whose columns all have their motion are skipped.
  std::array<uint64_t, kMaxMaskColumns / 64> open{};
  const std::size_t words = (cols + 63) / 64;
  for (std::size_t w = 0; w < words; ++w) {
    const std::size_t n = std::min<std::size_t>(64, cols - 64 * w);
    open[w] = n == 64 ? ~uint64_t{0} : (uint64_t{1} << n) - 1;
  }
  for (std::size_t r = 0; r < planes && moved < image.cols; ++r) {
    const std::size_t base = r * cols;
    for (std::size_t w = 0; w < words; ++w) {
      if (open[w] == 0) continue;
      const std::size_t c0 = 64 * w;
      uint64_t hits = returns_mask(&image.range_m[base + c0], std::min<std::size_t>(64, cols - c0)) & open[w];
      open[w] &= ~hits;
      for (; hits != 0; hits &= hits - 1) {
        const auto c = c0 + static_cast<std::size_t>(std::countr_zero(hits));
        take(c, base + c);
        ++moved;
      }
    }
  }
  return moved;
}

// Every return of plane row r moved by its column's motion: x' = m0 x + m1 y + m2 z + m9 (and so on), evaluated left
// to right.
void move_returns(std::span<const ColumnMotion> columns, drivers::RangeImage& image) noexcept {
  const auto rows = static_cast<std::size_t>(image.rows), cols = static_cast<std::size_t>(image.cols);
  const std::size_t planes = rows * static_cast<std::size_t>(image.layers);
  for (std::size_t r = 0; r < planes; ++r) {
    float* x = &image.x[r * cols];
    float* y = &image.y[r * cols];
    float* z = &image.z[r * cols];
    const float* range = &image.range_m[r * cols];
    for (std::size_t c = 0; c < cols; ++c) {
      if (!(range[c] > 0.0f)) continue;
      const auto& m = columns[c].m;
      const float px = x[c], py = y[c], pz = z[c];
      x[c] = m[0] * px + m[1] * py + m[2] * pz + m[9];
      y[c] = m[3] * px + m[4] * py + m[5] * pz + m[10];
      z[c] = m[6] * px + m[7] * py + m[8] * pz + m[11];
    }
  }
}

// One plane row of the image, columns [0, cols): `m` the motions by element (element k of column c at k * cols + c),
// `skewed` (when not null) receives the row before the move.
struct RowSpan {
  float* x;
  float* y;
  float* z;
  const float* range;
  float* skewed_x;  // null: no copy
  float* skewed_y;
  float* skewed_z;
};

// The columns [c, cols) of the row one by one; returns cols.
std::size_t move_row_scalar(std::span<const ColumnMotion> columns, const RowSpan& row, std::size_t c,
                            std::size_t cols) noexcept {
  for (; c < cols; ++c) {
    const float px = row.x[c], py = row.y[c], pz = row.z[c];
    if (row.skewed_x != nullptr) row.skewed_x[c] = px, row.skewed_y[c] = py, row.skewed_z[c] = pz;
    if (!(row.range[c] > 0.0f)) continue;
    const auto& mc = columns[c].m;
    row.x[c] = mc[0] * px + mc[1] * py + mc[2] * pz + mc[9];
    row.y[c] = mc[3] * px + mc[4] * py + mc[5] * pz + mc[10];
    row.z[c] = mc[6] * px + mc[7] * py + mc[8] * pz + mc[11];
  }
  return c;
}

#if defined(__SSE2__)
// Four columns at a time from column c while four remain; returns the first column not done.
std::size_t move_row_sse2(const float* m, const RowSpan& row, std::size_t c, std::size_t cols) noexcept {
  const auto element = [&](std::size_t k, std::size_t at) noexcept { return _mm_loadu_ps(m + k * cols + at); };
  const __m128 zero = _mm_setzero_ps();
  for (; c + 4 <= cols; c += 4) {
    const __m128 px = _mm_loadu_ps(row.x + c), py = _mm_loadu_ps(row.y + c), pz = _mm_loadu_ps(row.z + c);
    if (row.skewed_x != nullptr) {
      _mm_storeu_ps(row.skewed_x + c, px);
      _mm_storeu_ps(row.skewed_y + c, py);
      _mm_storeu_ps(row.skewed_z + c, pz);
    }
    const __m128 has = _mm_cmpgt_ps(_mm_loadu_ps(row.range + c), zero);  // false for NaN, as !(range > 0) skips
    if (_mm_movemask_ps(has) == 0) continue;
    const auto row_of = [&](std::size_t k0, std::size_t t) noexcept {
      return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(element(k0, c), px), _mm_mul_ps(element(k0 + 1, c), py)),
                                   _mm_mul_ps(element(k0 + 2, c), pz)),
                        element(t, c));
    };
    const auto keep = [&](__m128 moved_value, __m128 old) noexcept {
      return _mm_or_ps(_mm_and_ps(has, moved_value), _mm_andnot_ps(has, old));
    };
    _mm_storeu_ps(row.x + c, keep(row_of(0, 9), px));
    _mm_storeu_ps(row.y + c, keep(row_of(3, 10), py));
    _mm_storeu_ps(row.z + c, keep(row_of(6, 11), pz));
  }
  return c;
}
#endif

#if defined(DRIVABLE_FRONT_AVX2)
// One moved coordinate of eight columns: ((m[k0] x + m[k0+1] y) + m[k0+2] z) + m[t], element rows of `m` `cols` apart.
__attribute__((target("avx2"))) inline __m256 moved_avx2(const float* m, std::size_t cols, std::size_t k0,
                                                         std::size_t t, __m256 px, __m256 py, __m256 pz) noexcept {
  const __m256 a = _mm256_mul_ps(_mm256_loadu_ps(m + k0 * cols), px);
  const __m256 b = _mm256_mul_ps(_mm256_loadu_ps(m + (k0 + 1) * cols), py);
  const __m256 c = _mm256_mul_ps(_mm256_loadu_ps(m + (k0 + 2) * cols), pz);
  return _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(a, b), c), _mm256_loadu_ps(m + t * cols));
}

// move_row_sse2 eight columns at a time.
__attribute__((target("avx2"))) std::size_t move_row_avx2(const float* m, const RowSpan& row, std::size_t c,
                                                           std::size_t cols) noexcept {
  const __m256 zero = _mm256_setzero_ps();
  for (; c + 8 <= cols; c += 8) {
    const __m256 px = _mm256_loadu_ps(row.x + c), py = _mm256_loadu_ps(row.y + c), pz = _mm256_loadu_ps(row.z + c);
    if (row.skewed_x != nullptr) {
      _mm256_storeu_ps(row.skewed_x + c, px);
      _mm256_storeu_ps(row.skewed_y + c, py);
      _mm256_storeu_ps(row.skewed_z + c, pz);
    }
    const __m256 has = _mm256_cmp_ps(_mm256_loadu_ps(row.range + c), zero, _CMP_GT_OQ);  // false for NaN
    if (_mm256_movemask_ps(has) == 0) continue;
    _mm256_storeu_ps(row.x + c, _mm256_blendv_ps(px, moved_avx2(m + c, cols, 0, 9, px, py, pz), has));
    _mm256_storeu_ps(row.y + c, _mm256_blendv_ps(py, moved_avx2(m + c, cols, 3, 10, px, py, pz), has));
    _mm256_storeu_ps(row.z + c, _mm256_blendv_ps(pz, moved_avx2(m + c, cols, 6, 11, px, py, pz), has));
  }
  return c;
}
#endif

// Moves every plane row with the motions by element, copying layer 0 into `skewed` on the way when it is given.
void move_all(std::span<const ColumnMotion> columns, const float* by_element, drivers::RangeImage& image,
              const SkewedCopy* skewed, FrontSimd simd) noexcept {
  const auto rows = static_cast<std::size_t>(image.rows), cols = static_cast<std::size_t>(image.cols);
  const std::size_t planes = rows * static_cast<std::size_t>(image.layers);
  for (std::size_t r = 0; r < planes; ++r) {
    const std::size_t at = r * cols;
    const bool copy = skewed != nullptr && r < rows;
    const RowSpan row{&image.x[at], &image.y[at], &image.z[at], &image.range_m[at],
                      copy ? skewed->x.data() + at : nullptr, copy ? skewed->y.data() + at : nullptr,
                      copy ? skewed->z.data() + at : nullptr};
    std::size_t c = 0;
#if defined(DRIVABLE_FRONT_AVX2)
    if (simd == FrontSimd::kAvx2 && front_avx2_available()) c = move_row_avx2(by_element, row, c, cols);
#else
    (void)simd;
#endif
#if defined(__SSE2__)
    c = move_row_sse2(by_element, row, c, cols);
#else
    (void)by_element;
#endif
    move_row_scalar(columns, row, c, cols);
  }
}

void lay_out_by_element(std::span<const ColumnMotion> columns, std::size_t cols, std::span<float> by_element) noexcept {
  for (std::size_t c = 0; c < cols; ++c)
    for (std::size_t k = 0; k < 12; ++k) by_element[k * cols + c] = columns[c].m[k];
}

}  // namespace

int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image, std::span<ColumnMotion> columns) noexcept {
  if (motion.count <= 0 || !reference.valid || columns.size() < static_cast<std::size_t>(image.cols)) return 0;
  const int moved = column_motions(motion, reference, start_time_ns, image, columns);
  move_returns(columns, image);
  return moved;
}

int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image, std::span<ColumnMotion> columns, std::span<float> by_element) noexcept {
  const auto cols = static_cast<std::size_t>(std::max(image.cols, 0));
#if defined(__SSE2__)
  if (by_element.size() < 12 * cols) return deskew_image(motion, reference, start_time_ns, image, columns);
  if (motion.count <= 0 || !reference.valid || columns.size() < cols) return 0;
  const int moved = column_motions(motion, reference, start_time_ns, image, columns);
  lay_out_by_element(columns, cols, by_element);
  move_all(columns, by_element.data(), image, nullptr, FrontSimd::kBaseline);
  return moved;
#else
  (void)by_element;
  (void)cols;
  return deskew_image(motion, reference, start_time_ns, image, columns);
#endif
}

int deskew_image(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                 drivers::RangeImage& image, std::span<ColumnMotion> columns, std::span<float> by_element,
                 const SkewedCopy& skewed, FrontSimd simd) noexcept {
  const auto cols = static_cast<std::size_t>(std::max(image.cols, 0));
  const std::size_t n = static_cast<std::size_t>(std::max(image.rows, 0)) * cols;
  const bool fits = skewed.x.size() >= n && skewed.y.size() >= n && skewed.z.size() >= n;
  if (!fits || by_element.size() < 12 * cols || motion.count <= 0 || !reference.valid || columns.size() < cols) {
    if (fits) {
      std::copy_n(image.x.begin(), n, skewed.x.begin());
      std::copy_n(image.y.begin(), n, skewed.y.begin());
      std::copy_n(image.z.begin(), n, skewed.z.begin());
    }
    return deskew_image(motion, reference, start_time_ns, image, columns, by_element);
  }
  const int moved = column_motions(motion, reference, start_time_ns, image, columns);
  lay_out_by_element(columns, cols, by_element);
  move_all(columns, by_element.data(), image, &skewed, simd);
  return moved;
}

DeskewStage::DeskewStage(int image_cols)
    : columns_(static_cast<std::size_t>(std::max(image_cols, 0))),
      by_element_(12 * static_cast<std::size_t>(std::max(image_cols, 0)), 0.0f) {}

void DeskewStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  b.deskewed = false;
  if (frame.scan.frame != drivers::ScanFrame::kVehicle || frame.motion.count <= 0 || !frame.pose.valid) return;
  auto& image = frame.scan.image;
  const std::size_t n = std::min(static_cast<std::size_t>(image.pixels_per_layer()), b.skewed_x.size());
  if (n == static_cast<std::size_t>(image.pixels_per_layer()) && b.skewed_y.size() >= n && b.skewed_z.size() >= n) {
    // The copy for the range map is written by the same pass that moves the points.
    const SkewedCopy skewed{b.skewed_x, b.skewed_y, b.skewed_z};
    b.deskewed = deskew_image(frame.motion, frame.pose, frame.scan.start_time_ns, image, columns_, by_element_, skewed,
                              simd_) > 0;
    return;
  }
  std::copy_n(image.x.begin(), n, b.skewed_x.begin());
  std::copy_n(image.y.begin(), n, b.skewed_y.begin());
  std::copy_n(image.z.begin(), n, b.skewed_z.begin());
  b.deskewed = deskew_image(frame.motion, frame.pose, frame.scan.start_time_ns, image, columns_, by_element_) > 0;
}

}  // namespace drivable::pipeline
