#include "pipeline/stages/ground_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <limits>

namespace drivable::pipeline {
namespace {

constexpr float kXi = 1e-3f;  // the "tiny positive number" of Eq. 7, grey levels

void saturating_increment(uint16_t& v) noexcept {
  if (v != std::numeric_limits<uint16_t>::max()) ++v;
}

}  // namespace

void init_reference(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const uint8_t> cell_state,
                    std::span<const float> cell_min_z, const GroundModelParams& params, std::span<uint16_t> low_count,
                    std::span<float> g) noexcept {
  std::fill(g.begin(), g.end(), 0.0f);
  std::fill(low_count.begin(), low_count.end(), uint16_t{0});
  const std::size_t n = pixel_cell.size();
  // g accumulates the sum of the low points first, then becomes the grey value.
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t cell = pixel_cell[i];
    if (cell < 0) continue;
    const auto c = static_cast<std::size_t>(cell);
    if (cell_state[c] != static_cast<uint8_t>(CellState::kGround)) continue;
    const float z = points.z[i];
    if (z - cell_min_z[c] < params.low_band_m) {
      g[c] += z;
      saturating_increment(low_count[c]);
    }
  }
  const float h = params.height_limit_m;
  const std::size_t cells = g.size();
  for (std::size_t c = 0; c < cells; ++c) {
    if (low_count[c] == 0) continue;
    const float value = g_from_height(g[c] / static_cast<float>(low_count[c]), h);
    g[c] = (value > 0.0f && value <= 255.0f) ? value : 0.0f;
  }
}

void dilate_unknown(std::span<const float> src, int rows, int cols, std::span<float> scratch,
                    std::span<float> dst) noexcept {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr int kRadius = 2;  // 5 x 5 window = the 24-neighbourhood
  // The minimum over a square window is separable: first along each row (into scratch), then along each column.
  // Zero (unknown) values do not take part, so they read as +inf; dst holds that copy during the row pass. Every
  // loop is a plain branch-free pass over a row so that the compiler vectorises it.
  const std::size_t n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  for (std::size_t i = 0; i < n; ++i) dst[i] = src[i] > 0.0f ? src[i] : kInf;
  const auto ucols = static_cast<std::size_t>(cols);
  for (int r = 0; r < rows; ++r) {
    const float* in = dst.data() + static_cast<std::size_t>(r) * ucols;
    float* out = scratch.data() + static_cast<std::size_t>(r) * ucols;
    const int inner_begin = std::min(kRadius, cols), inner_end = std::max(inner_begin, cols - kRadius);
    for (int c = 0; c < inner_begin; ++c) {
      float m = kInf;
      for (int k = 0; k <= std::min(cols - 1, c + kRadius); ++k) m = std::min(m, in[k]);
      out[c] = m;
    }
    for (int k = inner_begin; k < inner_end; ++k) {
      out[k] = std::min(std::min(std::min(in[k - 2], in[k - 1]), std::min(in[k + 1], in[k + 2])), in[k]);
    }
    for (int c = inner_end; c < cols; ++c) {
      float m = kInf;
      for (int k = std::max(0, c - kRadius); k < cols; ++k) m = std::min(m, in[k]);
      out[c] = m;
    }
  }
  for (int r = 0; r < rows; ++r) {
    const int lo = std::max(0, r - kRadius), hi = std::min(rows - 1, r + kRadius);
    const float* in = src.data() + static_cast<std::size_t>(r) * ucols;
    float* out = dst.data() + static_cast<std::size_t>(r) * ucols;
    const float* s0 = scratch.data() + static_cast<std::size_t>(lo) * ucols;
    for (int c = 0; c < cols; ++c) out[c] = s0[c];
    for (int k = lo + 1; k <= hi; ++k) {
      const float* s = scratch.data() + static_cast<std::size_t>(k) * ucols;
      for (int c = 0; c < cols; ++c) out[c] = std::min(out[c], s[c]);
    }
    for (int c = 0; c < cols; ++c) out[c] = in[c] != 0.0f ? in[c] : (out[c] < kInf ? out[c] : 0.0f);
  }
}

void extremum_filter(std::span<const float> src, int rows, int cols, int offset_near, int offset_far,
                     std::span<float> dst) noexcept {
  const std::array<int, 4> offsets{-offset_far, -offset_near, offset_near, offset_far};
  const int reach = std::max(std::abs(offset_near), std::abs(offset_far));
  const auto stride = static_cast<std::ptrdiff_t>(cols);
  // Neighbour offsets in the flat index, in the order of the general path (column then row, per offset).
  std::array<std::ptrdiff_t, 8> flat{};
  for (std::size_t k = 0; k < 4; ++k) {
    flat[2 * k] = offsets[k];
    flat[2 * k + 1] = offsets[k] * stride;
  }
  for (int r = 0; r < rows; ++r) {
    const bool inner_row = r >= reach && r + reach < rows;
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
      const float centre = src[i];
      dst[i] = centre;
      if (centre <= 0.0f) continue;
      std::array<float, 8> v{};
      int n = 0;
      if (inner_row && c >= reach && c + reach < cols) {
        // Every neighbour is inside the grid: no bounds checks.
        const float* p = src.data() + i;
        for (std::size_t k = 0; k < 8; ++k) {
          const float x = p[flat[k]];
          if (x > 0.0f) v[static_cast<std::size_t>(n++)] = x;
        }
      } else {
        for (int a : offsets) {
          const int cc = c + a;
          if (cc >= 0 && cc < cols) {
            const float x = src[i - static_cast<std::size_t>(c) + static_cast<std::size_t>(cc)];
            if (x > 0.0f) v[static_cast<std::size_t>(n++)] = x;
          }
          const int rr = r + a;
          if (rr >= 0 && rr < rows) {
            const float x = src[static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c)];
            if (x > 0.0f) v[static_cast<std::size_t>(n++)] = x;
          }
        }
      }
      if (n < 2) continue;
      float lo = v[0], hi = v[0], sum = 0.0f;
      for (int k = 0; k < n; ++k) {
        lo = std::min(lo, v[static_cast<std::size_t>(k)]);
        hi = std::max(hi, v[static_cast<std::size_t>(k)]);
        sum += v[static_cast<std::size_t>(k)];
      }
      if (centre < hi && centre > lo) continue;  // not a local extremum
      if (hi == lo) {
        dst[i] = lo;  // equal weights of equal values: Eq. 7 gives that value
        continue;
      }
      const float ave = sum / static_cast<float>(n);
      float wsum = 0.0f, acc = 0.0f;
      for (int k = 0; k < n; ++k) {
        const float d = std::fabs(v[static_cast<std::size_t>(k)] - ave) + kXi;
        const float w = 1.0f / (d * d);
        wsum += w;
        acc += w * v[static_cast<std::size_t>(k)];
      }
      dst[i] = acc / wsum;
    }
  }
}

int label_points(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const float> g,
                 const GroundModelParams& params, std::span<uint8_t> point_label,
                 std::span<uint16_t> cell_ground_points, std::span<uint16_t> cell_obstacle_points) noexcept {
  std::fill(cell_ground_points.begin(), cell_ground_points.end(), uint16_t{0});
  std::fill(cell_obstacle_points.begin(), cell_obstacle_points.end(), uint16_t{0});
  int ground = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t cell = pixel_cell[i];
    if (cell < 0) {
      point_label[i] = static_cast<uint8_t>(PointLabel::kNone);
      continue;
    }
    const auto c = static_cast<std::size_t>(cell);
    const float gv = g[c];
    const bool is_ground =
        gv > 0.0f && std::fabs(height_from_g(gv, params.height_limit_m) - points.z[i]) < params.point_ground_m;
    if (is_ground) {
      point_label[i] = static_cast<uint8_t>(PointLabel::kGround);
      saturating_increment(cell_ground_points[c]);
      ++ground;
    } else {
      point_label[i] = static_cast<uint8_t>(PointLabel::kObstacle);
      saturating_increment(cell_obstacle_points[c]);
    }
  }
  return ground;
}

int mark_steps(std::span<const float> g, int rows, int cols, const GroundModelParams& params,
               std::span<uint8_t> step) noexcept {
  std::fill(step.begin(), step.end(), uint8_t{0});
  // In grey levels: the threshold scales like the heights (Eq. 5).
  const float limit1 = params.max_step_m * 255.0f / params.height_limit_m;
  const float limit2 = params.max_step2_m * 255.0f / params.height_limit_m;
  // Two passes: a branch-free (vectorisable) pass that flags, per cell, which of its four pairs (right 1, right 2,
  // down 1, down 2) is a step (bits 0-3), then the marking from the flagged cells only. Marks are bit 7, so a mark
  // written ahead of the scan does not hide the flags of the cell it lands on.
  const auto row_stride = static_cast<std::size_t>(cols);
  const auto is_step = [](float a, float b, float limit) noexcept {
    return static_cast<uint8_t>((a > 0.0f) & (b > 0.0f) & (std::fabs(a - b) > limit));
  };
  for (int r = 0; r < rows; ++r) {
    const float* row = g.data() + static_cast<std::size_t>(r) * row_stride;
    uint8_t* flags = step.data() + static_cast<std::size_t>(r) * row_stride;
    for (int c = 0; c + 2 < cols; ++c) {
      flags[c] = static_cast<uint8_t>(is_step(row[c], row[c + 1], limit1) | (is_step(row[c], row[c + 2], limit2) << 1));
    }
    if (cols >= 2) flags[cols - 2] = is_step(row[cols - 2], row[cols - 1], limit1);
    if (r + 1 < rows) {
      const float* down1 = row + row_stride;
      for (int c = 0; c < cols; ++c) flags[c] = static_cast<uint8_t>(flags[c] | (is_step(row[c], down1[c], limit1) << 2));
    }
    if (r + 2 < rows) {
      const float* down2 = row + 2 * row_stride;
      for (int c = 0; c < cols; ++c) flags[c] = static_cast<uint8_t>(flags[c] | (is_step(row[c], down2[c], limit2) << 3));
    }
  }
  const auto mark_from = [&](std::size_t a, std::size_t stride, int span, float limit) noexcept {
    const std::size_t b = a + stride * static_cast<std::size_t>(span);
    const float low = std::min(g[a], g[b]);
    for (int k = 0; k <= span; ++k) {
      const std::size_t i = a + stride * static_cast<std::size_t>(k);
      if (g[i] - low > 0.5f * limit) step[i] = static_cast<uint8_t>(step[i] | 0x80u);
    }
  };
  const std::size_t cells = static_cast<std::size_t>(rows) * row_stride;
  for (std::size_t i = 0; i < cells; ++i) {
    const unsigned f = step[i] & 0x0Fu;
    if (f == 0) continue;
    if (f & 1u) mark_from(i, 1, 1, limit1);
    if (f & 2u) mark_from(i, 1, 2, limit2);
    if (f & 4u) mark_from(i, row_stride, 1, limit1);
    if (f & 8u) mark_from(i, row_stride, 2, limit2);
  }
  for (std::size_t i = 0; i < cells; ++i) step[i] = static_cast<uint8_t>(step[i] >> 7);
  int n = 0;
  for (uint8_t s : step) n += s;
  return n;
}

}  // namespace drivable::pipeline
