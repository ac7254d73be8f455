#include "pipeline/stages/deskew.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

#if defined(__SSE2__)
#include <emmintrin.h>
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

}  // namespace

EgoPose motion_pose_at(const MotionSamples& motion, int64_t time_ns) noexcept {
  if (motion.count <= 0) return EgoPose{};
  const auto& s = motion.pose;
  const auto last = static_cast<std::size_t>(motion.count - 1);
  if (time_ns <= s[0].time_ns) return s[0];
  if (time_ns >= s[last].time_ns) return s[last];
  std::size_t k = 0;
  while (k + 1 < last && s[k + 1].time_ns <= time_ns) ++k;
  const EgoPose& a = s[k];
  const EgoPose& b = s[k + 1];
  const double span = static_cast<double>(b.time_ns - a.time_ns);
  const double u = span > 0.0 ? static_cast<double>(time_ns - a.time_ns) / span : 0.0;
  const auto lerp = [u](double x, double y) { return x + (y - x) * u; };
  const auto lerp_angle = [u](double x, double y) { return x + std::remainder(y - x, 2.0 * std::numbers::pi) * u; };
  return EgoPose{time_ns,
                 lerp(a.x, b.x),
                 lerp(a.y, b.y),
                 lerp(a.z, b.z),
                 lerp_angle(a.roll, b.roll),
                 lerp_angle(a.pitch, b.pitch),
                 lerp_angle(a.yaw, b.yaw),
                 true};
}

namespace {

// The motion of every column with a return (the first loop of deskew_image). Returns the columns with a return.
int column_motions(const MotionSamples& motion, const EgoPose& reference, int64_t start_time_ns,
                   const drivers::RangeImage& image, std::span<ColumnMotion> columns) noexcept {
  const Eigen::Isometry3d to_reference = to_matrix(reference).inverse();
  const auto rows = static_cast<std::size_t>(image.rows), cols = static_cast<std::size_t>(image.cols);
  const std::size_t planes = rows * static_cast<std::size_t>(image.layers);
  // Row order everywhere: the image is row-major, a column walk would miss the cache on every pixel.
  for (std::size_t c = 0; c < cols; ++c) columns[c].has_return = false;
  int moved = 0;
  for (std::size_t r = 0; r < planes && moved < image.cols; ++r) {
    const std::size_t base = r * cols;
    for (std::size_t c = 0; c < cols; ++c) {
      if (columns[c].has_return || !(image.range_m[base + c] > 0.0f)) continue;
      const int64_t t = start_time_ns + static_cast<int64_t>(image.time_offset_ns[base + c]);
      const Eigen::Isometry3d m = to_reference * to_matrix(motion_pose_at(motion, t));
      auto& out = columns[c].m;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) out[static_cast<std::size_t>(3 * i + j)] = static_cast<float>(m.linear()(i, j));
        out[static_cast<std::size_t>(9 + i)] = static_cast<float>(m.translation()(i));
      }
      columns[c].has_return = true;
      ++moved;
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
  for (std::size_t c = 0; c < cols; ++c)
    for (std::size_t k = 0; k < 12; ++k) by_element[k * cols + c] = columns[c].m[k];
  const std::size_t planes = static_cast<std::size_t>(image.rows) * static_cast<std::size_t>(image.layers);
  const float* m = by_element.data();
  const auto element = [&](std::size_t k, std::size_t c) noexcept { return _mm_loadu_ps(m + k * cols + c); };
  const __m128 zero = _mm_setzero_ps();
  for (std::size_t r = 0; r < planes; ++r) {
    float* x = &image.x[r * cols];
    float* y = &image.y[r * cols];
    float* z = &image.z[r * cols];
    const float* range = &image.range_m[r * cols];
    std::size_t c = 0;
    for (; c + 4 <= cols; c += 4) {
      const __m128 has = _mm_cmpgt_ps(_mm_loadu_ps(range + c), zero);  // false for NaN, as !(range > 0) skips
      if (_mm_movemask_ps(has) == 0) continue;
      const __m128 px = _mm_loadu_ps(x + c), py = _mm_loadu_ps(y + c), pz = _mm_loadu_ps(z + c);
      const auto row_of = [&](std::size_t k0, std::size_t t) noexcept {
        return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(element(k0, c), px), _mm_mul_ps(element(k0 + 1, c), py)),
                                     _mm_mul_ps(element(k0 + 2, c), pz)),
                          element(t, c));
      };
      const auto keep = [&](__m128 moved_value, __m128 old) noexcept {
        return _mm_or_ps(_mm_and_ps(has, moved_value), _mm_andnot_ps(has, old));
      };
      _mm_storeu_ps(x + c, keep(row_of(0, 9), px));
      _mm_storeu_ps(y + c, keep(row_of(3, 10), py));
      _mm_storeu_ps(z + c, keep(row_of(6, 11), pz));
    }
    for (; c < cols; ++c) {
      if (!(range[c] > 0.0f)) continue;
      const auto& mc = columns[c].m;
      const float px = x[c], py = y[c], pz = z[c];
      x[c] = mc[0] * px + mc[1] * py + mc[2] * pz + mc[9];
      y[c] = mc[3] * px + mc[4] * py + mc[5] * pz + mc[10];
      z[c] = mc[6] * px + mc[7] * py + mc[8] * pz + mc[11];
    }
  }
  return moved;
#else
  (void)by_element;
  (void)cols;
  return deskew_image(motion, reference, start_time_ns, image, columns);
#endif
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
  std::copy_n(image.x.begin(), n, b.skewed_x.begin());
  std::copy_n(image.y.begin(), n, b.skewed_y.begin());
  std::copy_n(image.z.begin(), n, b.skewed_z.begin());
  b.deskewed = deskew_image(frame.motion, frame.pose, frame.scan.start_time_ns, image, columns_, by_element_) > 0;
}

}  // namespace drivable::pipeline
