#include "pipeline/stages/road_candidates.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::pipeline {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// Eq. 8 neighbours farther than this from the point (metres) do not take part (docs/perception.md).
constexpr float kEq8ReachM = 0.3f;
constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kDegToRad = kPi / 180.0f;

// 1 / sqrt(v) for v > 0: the SSE estimate (12 bits) refined by one Newton step (about 23 bits), several times
// cheaper than a square root and a division on the per-pixel path of Eq. 9.
[[maybe_unused]] float inv_sqrt(float v) noexcept {
#if defined(__SSE__)
  const float y = _mm_cvtss_f32(_mm_rsqrt_ss(_mm_set_ss(v)));
  return y * (1.5f - 0.5f * v * y * y);
#else
  return 1.0f / std::sqrt(v);
#endif
}

// acos with an error below 1e-4 rad: Abramowitz & Stegun 4.4.45 on [0, 1], mirrored for negative arguments.
[[maybe_unused]] float fast_acos(float x) noexcept {
  const float a = std::min(std::fabs(x), 1.0f);
  const float one_minus = 1.0f - a;
  const float root = one_minus > 0.0f ? one_minus * inv_sqrt(one_minus) : 0.0f;
  const float r = root * (1.5707288f + a * (-0.2121144f + a * (0.0742610f - 0.0187293f * a)));
  return x < 0.0f ? kPi - r : r;
}

float squared_distance(const PointsView& p, std::size_t a, std::size_t b) noexcept {
  const float dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], dz = p.z[a] - p.z[b];
  return dx * dx + dy * dy + dz * dz;
}

float distance(const PointsView& p, std::size_t a, std::size_t b) noexcept {
  const float dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b], dz = p.z[a] - p.z[b];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// Population variance of gaps[0..n); +inf when fewer than two gaps (fewer than three points).
float gap_variance(const float* gaps, int n) noexcept {
  if (n < 2) return kInf;
  float sum = 0.0f;
  for (int k = 0; k < n; ++k) sum += gaps[k];
  const float mean = sum / static_cast<float>(n);
  float acc = 0.0f;
  for (int k = 0; k < n; ++k) acc += (gaps[k] - mean) * (gaps[k] - mean);
  return acc / static_cast<float>(n);
}

// s_d of Eq. 9 from the gaps between consecutive neighbours of each side (nearest first).
float side_deviation(const float* left_gaps, int n_left, const float* right_gaps, int n_right) noexcept {
  return std::sqrt(std::min(gap_variance(left_gaps, n_left - 1), gap_variance(right_gaps, n_right - 1)));
}

// s_a of Eq. 9: pi minus the mean angle between p -> L_n and p -> R_n; +inf without a pair.
float angle_smoothness(const PointsView& p, std::size_t centre, const int32_t* left, int n_left, const int32_t* right,
                       int n_right) noexcept {
  const int pairs = std::min(n_left, n_right);
  if (pairs == 0) return kInf;
  const float cx = p.x[centre], cy = p.y[centre], cz = p.z[centre];
  // Gather first, then a branch-free loop the compiler can vectorise.
  std::array<float, kMaxSmoothnessNeighbours> ax, ay, az, bx, by, bz;  // first `pairs` entries used
  for (int k = 0; k < pairs; ++k) {
    const auto l = static_cast<std::size_t>(left[k]), r = static_cast<std::size_t>(right[k]);
    const auto uk = static_cast<std::size_t>(k);
    ax[uk] = p.x[l] - cx;
    ay[uk] = p.y[l] - cy;
    az[uk] = p.z[l] - cz;
    bx[uk] = p.x[r] - cx;
    by[uk] = p.y[r] - cy;
    bz[uk] = p.z[r] - cz;
  }
  std::array<float, kMaxSmoothnessNeighbours> angle;
#if defined(__SSE2__)
  // Four pairs at a time with the same operations in the same order as the scalar path (bit-identical angles); the
  // lanes past `pairs` are zero vectors (cosine 1) and are not summed.
  const int padded = (pairs + 3) & ~3;
  for (int k = pairs; k < padded; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    ax[uk] = ay[uk] = az[uk] = bx[uk] = by[uk] = bz[uk] = 0.0f;
  }
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
  const __m128 three_halves = _mm_set1_ps(1.5f), pi = _mm_set1_ps(kPi);
  const __m128 sign = _mm_set1_ps(-0.0f);
  const auto rsqrt = [&](__m128 v) noexcept {
    const __m128 y = _mm_rsqrt_ps(v);
    return _mm_mul_ps(y, _mm_sub_ps(three_halves, _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(half, v), y), y)));
  };
  for (int k = 0; k < padded; k += 4) {
    const auto uk = static_cast<std::size_t>(k);
    const __m128 vax = _mm_loadu_ps(&ax[uk]), vay = _mm_loadu_ps(&ay[uk]), vaz = _mm_loadu_ps(&az[uk]);
    const __m128 vbx = _mm_loadu_ps(&bx[uk]), vby = _mm_loadu_ps(&by[uk]), vbz = _mm_loadu_ps(&bz[uk]);
    const __m128 na = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vax, vax), _mm_mul_ps(vay, vay)), _mm_mul_ps(vaz, vaz));
    const __m128 nb = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vbx, vbx), _mm_mul_ps(vby, vby)), _mm_mul_ps(vbz, vbz));
    const __m128 norms2 = _mm_mul_ps(na, nb);
    const __m128 dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vax, vbx), _mm_mul_ps(vay, vby)), _mm_mul_ps(vaz, vbz));
    const __m128 has_norm = _mm_cmpgt_ps(norms2, zero);
    // Lanes with a zero norm take cosine 1; rsqrt of 0 (inf) is masked out.
    const __m128 cosine = _mm_or_ps(_mm_and_ps(has_norm, _mm_mul_ps(dot, rsqrt(norms2))), _mm_andnot_ps(has_norm, one));
    // fast_acos, lane by lane.
    const __m128 a = _mm_min_ps(one, _mm_andnot_ps(sign, cosine));
    const __m128 one_minus = _mm_sub_ps(one, a);
    const __m128 positive = _mm_cmpgt_ps(one_minus, zero);
    const __m128 root = _mm_and_ps(positive, _mm_mul_ps(one_minus, rsqrt(one_minus)));
    const __m128 poly = _mm_add_ps(
        _mm_set1_ps(1.5707288f),
        _mm_mul_ps(a, _mm_add_ps(_mm_set1_ps(-0.2121144f),
                                 _mm_mul_ps(a, _mm_sub_ps(_mm_set1_ps(0.0742610f), _mm_mul_ps(_mm_set1_ps(0.0187293f), a))))));
    const __m128 r = _mm_mul_ps(root, poly);
    const __m128 negative = _mm_cmplt_ps(cosine, zero);
    _mm_storeu_ps(&angle[uk], _mm_or_ps(_mm_and_ps(negative, _mm_sub_ps(pi, r)), _mm_andnot_ps(negative, r)));
  }
#else
  for (int k = 0; k < pairs; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const float norms2 = (ax[uk] * ax[uk] + ay[uk] * ay[uk] + az[uk] * az[uk]) *
                         (bx[uk] * bx[uk] + by[uk] * by[uk] + bz[uk] * bz[uk]);
    const float dot = ax[uk] * bx[uk] + ay[uk] * by[uk] + az[uk] * bz[uk];
    const float cosine = norms2 > 0.0f ? dot * inv_sqrt(norms2) : 1.0f;
    angle[uk] = fast_acos(cosine);
  }
#endif
  // Summed in order, as the paper's mean.
  float angle_sum = 0.0f;
  for (int k = 0; k < pairs; ++k) angle_sum += angle[static_cast<std::size_t>(k)];
  return kPi - angle_sum / static_cast<float>(pairs);
}

// Eq. 9 given the neighbours (nearest first) and the gaps between consecutive neighbours of each side.
Smoothness smoothness_core(const PointsView& p, std::size_t centre, const int32_t* left, int n_left,
                           const int32_t* right, int n_right, const float* left_gaps, const float* right_gaps) noexcept {
  Smoothness s;
  s.s_d = side_deviation(left_gaps, n_left, right_gaps, n_right);
  s.s_a = angle_smoothness(p, centre, left, n_left, right, n_right);
  return s;
}

// The rise from a to b is steeper than `slope` (tan) plus `tolerance_m`.
bool too_steep(const PointsView& p, std::size_t a, std::size_t b, float slope, float tolerance_m) noexcept {
  const float dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
  return std::fabs(p.z[a] - p.z[b]) > slope * std::sqrt(dx * dx + dy * dy) + tolerance_m;
}

bool is_ground(uint8_t label) noexcept { return label == static_cast<uint8_t>(PointLabel::kGround); }
bool blocks_road(uint8_t label) noexcept { return label == static_cast<uint8_t>(PointLabel::kObstacle); }
}  // namespace

Smoothness beam_smoothness(const PointsView& points, int32_t centre, std::span<const int32_t> left,
                           std::span<const int32_t> right) noexcept {
  std::array<float, kMaxSmoothnessNeighbours> left_gaps{}, right_gaps{};
  const int n_left = std::min(static_cast<int>(left.size()), kMaxSmoothnessNeighbours);
  const int n_right = std::min(static_cast<int>(right.size()), kMaxSmoothnessNeighbours);
  for (int k = 0; k + 1 < n_left; ++k) {
    left_gaps[static_cast<std::size_t>(k)] =
        distance(points, static_cast<std::size_t>(left[static_cast<std::size_t>(k)]), static_cast<std::size_t>(left[static_cast<std::size_t>(k + 1)]));
  }
  for (int k = 0; k + 1 < n_right; ++k) {
    right_gaps[static_cast<std::size_t>(k)] =
        distance(points, static_cast<std::size_t>(right[static_cast<std::size_t>(k)]), static_cast<std::size_t>(right[static_cast<std::size_t>(k + 1)]));
  }
  return smoothness_core(points, static_cast<std::size_t>(centre), left.data(), n_left, right.data(), n_right,
                         left_gaps.data(), right_gaps.data());
}

int road_candidates(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                    std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                    std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                    std::span<uint8_t> candidate) noexcept {
  std::fill(candidate.begin(), candidate.end(), uint8_t{0});
  const int window = std::clamp(params.neighbours, 1, kMaxSmoothnessNeighbours);
  const float max_slope = std::tan(params.max_slope_deg * kDegToRad);
  const auto ucols = static_cast<std::size_t>(cols);
  // Per row: the ground columns in order, and for each ground point the next / previous ground point at least
  // `step` columns away (circular; -1 = none) with the distance to it.
  const std::span<int32_t> column = index_scratch.first(ucols);
  const std::span<int32_t> next = index_scratch.subspan(ucols, ucols);
  const std::span<int32_t> prev = index_scratch.subspan(2 * ucols, ucols);
  const std::span<float> gap_next = gap_scratch.first(ucols);
  const std::span<float> gap_prev = gap_scratch.subspan(ucols, ucols);
  int count = 0;
  for (int r = 0; r < rows; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    int m = 0;
    for (int c = 0; c < cols; ++c) {
      if (is_ground(point_label[row0 + static_cast<std::size_t>(c)])) column[static_cast<std::size_t>(m++)] = c;
    }
    if (m < 2) continue;
    const int step = stride.empty() ? 1 : std::clamp(stride[static_cast<std::size_t>(r)], 1, kMaxNeighbourStride);
    const int span_cols = window * step;  // neighbours lie within this many columns of the pixel
    // Column of ground point q (q in [0, 2m): the second lap is shifted by one turn).
    const auto col_of = [&](int q) noexcept {
      return q < m ? column[static_cast<std::size_t>(q)] : column[static_cast<std::size_t>(q - m)] + cols;
    };
    for (int k = 0, q = 1; k < m; ++k) {
      if (q <= k) q = k + 1;
      const int ck = column[static_cast<std::size_t>(k)];
      while (q < k + m && col_of(q) - ck < step) ++q;
      const int nk = q < k + m ? (q < m ? q : q - m) : -1;
      next[static_cast<std::size_t>(k)] = nk;
      if (nk >= 0) {
        gap_next[static_cast<std::size_t>(k)] =
            distance(points, row0 + static_cast<std::size_t>(ck), row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(nk)]));
      }
    }
    for (int k = m - 1, q = m - 2 + m; k >= 0; --k) {
      // Walk down from k + m - 1 (the previous lap) in the doubled index space.
      if (q >= k + m) q = k + m - 1;
      const int ck = column[static_cast<std::size_t>(k)] + cols;
      while (q > k && ck - col_of(q) < step) --q;
      const int pk = q > k ? (q < m ? q : q - m) : -1;
      prev[static_cast<std::size_t>(k)] = pk;
      if (pk >= 0) {
        gap_prev[static_cast<std::size_t>(k)] =
            distance(points, row0 + static_cast<std::size_t>(column[static_cast<std::size_t>(pk)]), row0 + static_cast<std::size_t>(ck - cols));
      }
    }
    // Integer modulo is slow on this path: indices wrap by one compare instead.
    const auto wrap = [](int v, int n) noexcept { return v < 0 ? v + n : (v >= n ? v - n : v); };
    for (int k = 0; k < m; ++k) {
      const int c = column[static_cast<std::size_t>(k)];
      const std::size_t i = row0 + static_cast<std::size_t>(c);
      // Eq. 8 on the four range-map neighbours (a neighbour without a point in the grid does not count).
      const uint8_t up = r + 1 < rows ? point_label[i + ucols] : uint8_t{0};
      const uint8_t down = r > 0 ? point_label[i - ucols] : uint8_t{0};
      const uint8_t left_label = point_label[row0 + static_cast<std::size_t>(wrap(c - 1, cols))];
      const uint8_t right_label = point_label[row0 + static_cast<std::size_t>(wrap(c + 1, cols))];
      // A neighbour farther than kEq8ReachM is not near enough to say anything about this point (a sparse sensor's
      // next beam up can land metres away, on a wall).
      const auto blocks = [&](uint8_t label, std::size_t j) noexcept {
        return blocks_road(label) && squared_distance(points, i, j) <= kEq8ReachM * kEq8ReachM;
      };
      if ((r + 1 < rows && blocks(up, i + ucols)) || (r > 0 && blocks(down, i - ucols)) ||
          blocks(left_label, row0 + static_cast<std::size_t>(wrap(c - 1, cols))) ||
          blocks(right_label, row0 + static_cast<std::size_t>(wrap(c + 1, cols)))) {
        continue;
      }
      if ((is_ground(up) && too_steep(points, i, i + ucols, max_slope, params.slope_tolerance_m)) ||
          (is_ground(down) && too_steep(points, i, i - ucols, max_slope, params.slope_tolerance_m))) {
        continue;
      }

      // Not value-initialised: only the first n_left / n_right entries are written and read (this runs per pixel).
      std::array<int32_t, kMaxSmoothnessNeighbours> left, right;
      std::array<float, kMaxSmoothnessNeighbours> left_gaps, right_gaps;
      int n_left = 0, n_right = 0;
      for (int kk = prev[static_cast<std::size_t>(k)]; kk >= 0 && kk != k && n_left < window;
           kk = prev[static_cast<std::size_t>(kk)]) {
        const int col = column[static_cast<std::size_t>(kk)];
        if (wrap(c - col, cols) > span_cols) break;
        left[static_cast<std::size_t>(n_left)] = static_cast<int32_t>(row0) + col;
        // Gap between this left neighbour and the next one further left.
        left_gaps[static_cast<std::size_t>(n_left)] = gap_prev[static_cast<std::size_t>(kk)];
        ++n_left;
      }
      for (int kk = next[static_cast<std::size_t>(k)]; kk >= 0 && kk != k && n_right < window;
           kk = next[static_cast<std::size_t>(kk)]) {
        const int col = column[static_cast<std::size_t>(kk)];
        if (wrap(col - c, cols) > span_cols) break;
        right[static_cast<std::size_t>(n_right)] = static_cast<int32_t>(row0) + col;
        right_gaps[static_cast<std::size_t>(n_right)] = gap_next[static_cast<std::size_t>(kk)];
        ++n_right;
      }
      // s_d first: it is cheap, and a pixel that fails it needs no angles.
      const float s_d = side_deviation(left_gaps.data(), n_left, right_gaps.data(), n_right);
      if (!(s_d < s_dth[static_cast<std::size_t>(r)])) continue;
      const float s_a = angle_smoothness(points, i, left.data(), n_left, right.data(), n_right);
      if (s_a < params.angle_threshold_rad) {
        candidate[i] = 1;
        ++count;
      }
    }
  }
  return count;
}

}  // namespace drivable::pipeline
