#include "pipeline/stages/smoothness_angles.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#define DRIVABLE_HAVE_AVX2_KERNEL 1
#include <immintrin.h>
#endif

namespace drivable::pipeline {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
// Abramowitz & Stegun 4.4.45: acos(a) ~ sqrt(1 - a) (c0 + c1 a + c2 a^2 + c3 a^3) on [0, 1].
constexpr float kC0 = 1.5707288f, kC1 = -0.2121144f, kC2 = 0.0742610f, kC3 = 0.0187293f;

// 1 / sqrt(v) for v > 0: the SSE estimate (12 bits) refined by one Newton step (about 23 bits).
float inv_sqrt(float v) noexcept {
#if defined(__SSE__)
  const float y = _mm_cvtss_f32(_mm_rsqrt_ss(_mm_set_ss(v)));
  return y * (1.5f - 0.5f * v * y * y);
#else
  return 1.0f / std::sqrt(v);
#endif
}

float fast_acos(float x) noexcept {
  const float a = std::min(std::fabs(x), 1.0f);
  const float one_minus = 1.0f - a;
  const float root = one_minus > 0.0f ? one_minus * inv_sqrt(one_minus) : 0.0f;
  const float r = root * (kC0 + a * (kC1 + a * (kC2 - kC3 * a)));
  return x < 0.0f ? kPi - r : r;
}

int clamp_pairs(int pairs) noexcept { return std::clamp(pairs, 0, kMaxSmoothnessNeighbours); }

#if defined(DRIVABLE_HAVE_AVX2_KERNEL)
bool detect_avx2() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}
// Resolved once at load time, so the hot path reads a constant (no lazy-init guard).
const bool kAvx2 = detect_avx2();
#endif

}  // namespace

namespace {

#if defined(__SSE2__)
// s_d of four lanes (the one-pixel gap_variance per lane: sum in order, mean, sum of squared deviations in order;
// sqrt and division are correctly rounded in SSE2 as in scalar code, and min differs from std::min only for NaN,
// not produced here). left(k) / right(k) load gap k of the four lanes.
template <typename LoadLeft, typename LoadRight>
__m128 side_deviation4(int n, LoadLeft left, LoadRight right) noexcept {
  const __m128 vcount = _mm_set1_ps(static_cast<float>(n));
  __m128 sum_l = _mm_setzero_ps(), sum_r = _mm_setzero_ps();
  for (int k = 0; k < n; ++k) {
    sum_l = _mm_add_ps(sum_l, left(k));
    sum_r = _mm_add_ps(sum_r, right(k));
  }
  const __m128 mean_l = _mm_div_ps(sum_l, vcount), mean_r = _mm_div_ps(sum_r, vcount);
  __m128 acc_l = _mm_setzero_ps(), acc_r = _mm_setzero_ps();
  for (int k = 0; k < n; ++k) {
    const __m128 dl = _mm_sub_ps(left(k), mean_l);
    const __m128 dr = _mm_sub_ps(right(k), mean_r);
    acc_l = _mm_add_ps(acc_l, _mm_mul_ps(dl, dl));
    acc_r = _mm_add_ps(acc_r, _mm_mul_ps(dr, dr));
  }
  return _mm_sqrt_ps(_mm_min_ps(_mm_div_ps(acc_l, vcount), _mm_div_ps(acc_r, vcount)));
}
#endif

// The portable per-lane s_d (the operations of side_deviation4 in one lane).
template <typename Load>
float side_deviation1(int n, Load load) noexcept {
  const auto count = static_cast<float>(n);
  float sum_l = 0.0f, sum_r = 0.0f;
  for (int k = 0; k < n; ++k) {
    sum_l += load(k, false);
    sum_r += load(k, true);
  }
  const float mean_l = sum_l / count, mean_r = sum_r / count;
  float acc_l = 0.0f, acc_r = 0.0f;
  for (int k = 0; k < n; ++k) {
    const float dl = load(k, false) - mean_l;
    const float dr = load(k, true) - mean_r;
    acc_l += dl * dl;
    acc_r += dr * dr;
  }
  return std::sqrt(std::min(acc_l / count, acc_r / count));
}

}  // namespace

void side_deviations(const GapBatch& batch, int gaps, AngleSums& s_d) noexcept {
  const int n = std::clamp(gaps, 1, kMaxSmoothnessNeighbours);
#if defined(__SSE2__)
  for (std::size_t half = 0; half < static_cast<std::size_t>(kAngleLanes); half += 4) {
    const auto left = [&](int k) noexcept { return _mm_load_ps(&batch.left[static_cast<std::size_t>(k)][half]); };
    const auto right = [&](int k) noexcept { return _mm_load_ps(&batch.right[static_cast<std::size_t>(k)][half]); };
    _mm_storeu_ps(&s_d[half], side_deviation4(n, left, right));
  }
#else
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
    s_d[lane] = side_deviation1(n, [&](int k, bool right) noexcept {
      return (right ? batch.right : batch.left)[static_cast<std::size_t>(k)][lane];
    });
  }
#endif
}

namespace {

// The gap counts of side_deviations_counted clamped to [0, kMaxSmoothnessNeighbours]; returns the largest.
int clamp_gap_counts(const GapCounts& left_gaps, const GapCounts& right_gaps, GapCounts& nl, GapCounts& nr) noexcept {
  const auto clamp_gaps = [](int n) noexcept { return std::clamp(n, 0, kMaxSmoothnessNeighbours); };
  int most = 0;
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
    nl[lane] = clamp_gaps(left_gaps[lane]);
    nr[lane] = clamp_gaps(right_gaps[lane]);
    most = std::max({most, nl[lane], nr[lane]});
  }
  return most;
}

}  // namespace

void side_deviations_counted_sse2(const GapBatch& batch, const GapCounts& left_gaps, const GapCounts& right_gaps,
                                  AngleSums& s_d) noexcept {
  GapCounts nl{}, nr{};
  const int most = clamp_gap_counts(left_gaps, right_gaps, nl, nr);
#if defined(__SSE2__)
  const __m128 inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128i two = _mm_set1_epi32(2);
  for (std::size_t half = 0; half < static_cast<std::size_t>(kAngleLanes); half += 4) {
    const __m128i count_l = _mm_loadu_si128(reinterpret_cast<const __m128i*>(nl.data() + half));
    const __m128i count_r = _mm_loadu_si128(reinterpret_cast<const __m128i*>(nr.data() + half));
    const __m128 fl = _mm_cvtepi32_ps(count_l), fr = _mm_cvtepi32_ps(count_r);
    // Gap k of a lane counts while k < its count: masked to +0, which leaves both sums exactly as they were.
    const auto counts = [&](int k, __m128i count) noexcept {
      return _mm_castsi128_ps(_mm_cmpgt_epi32(count, _mm_set1_epi32(k)));
    };
    __m128 sum_l = _mm_setzero_ps(), sum_r = _mm_setzero_ps();
    for (int k = 0; k < most; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      sum_l = _mm_add_ps(sum_l, _mm_and_ps(counts(k, count_l), _mm_load_ps(&batch.left[uk][half])));
      sum_r = _mm_add_ps(sum_r, _mm_and_ps(counts(k, count_r), _mm_load_ps(&batch.right[uk][half])));
    }
    const __m128 mean_l = _mm_div_ps(sum_l, fl), mean_r = _mm_div_ps(sum_r, fr);
    __m128 acc_l = _mm_setzero_ps(), acc_r = _mm_setzero_ps();
    for (int k = 0; k < most; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const __m128 dl = _mm_sub_ps(_mm_load_ps(&batch.left[uk][half]), mean_l);
      const __m128 dr = _mm_sub_ps(_mm_load_ps(&batch.right[uk][half]), mean_r);
      acc_l = _mm_add_ps(acc_l, _mm_and_ps(counts(k, count_l), _mm_mul_ps(dl, dl)));
      acc_r = _mm_add_ps(acc_r, _mm_and_ps(counts(k, count_r), _mm_mul_ps(dr, dr)));
    }
    // Fewer than two gaps: +inf (the division by a count of 0 or 1 is replaced, whatever it gave).
    const auto variance = [&](__m128 acc, __m128 f, __m128i count) noexcept {
      const __m128 few = _mm_castsi128_ps(_mm_cmplt_epi32(count, two));
      return _mm_or_ps(_mm_and_ps(few, inf), _mm_andnot_ps(few, _mm_div_ps(acc, f)));
    };
    // std::min(l, r) as written (r < l ? r : l), also for NaN.
    const __m128 vl = variance(acc_l, fl, count_l), vr = variance(acc_r, fr, count_r);
    const __m128 right_less = _mm_cmplt_ps(vr, vl);
    _mm_storeu_ps(&s_d[half], _mm_sqrt_ps(_mm_or_ps(_mm_and_ps(right_less, vr), _mm_andnot_ps(right_less, vl))));
  }
#else
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
    const auto variance = [&](const AngleBatch::Plane& gaps, int n) noexcept {
      if (n < 2) return std::numeric_limits<float>::infinity();
      float sum = 0.0f;
      for (int k = 0; k < n; ++k) sum += gaps[static_cast<std::size_t>(k)][lane];
      const float mean = sum / static_cast<float>(n);
      float acc = 0.0f;
      for (int k = 0; k < n; ++k) {
        const float d = gaps[static_cast<std::size_t>(k)][lane] - mean;
        acc += d * d;
      }
      return acc / static_cast<float>(n);
    };
    s_d[lane] = std::sqrt(std::min(variance(batch.left, nl[lane]), variance(batch.right, nr[lane])));
  }
#endif
}

void side_deviations_counted(const GapBatch& batch, const GapCounts& left_gaps, const GapCounts& right_gaps,
                             AngleSums& s_d) noexcept {
  if (avx2_available()) {
    side_deviations_counted_avx2(batch, left_gaps, right_gaps, s_d);
  } else {
    side_deviations_counted_sse2(batch, left_gaps, right_gaps, s_d);
  }
}

void run_side_deviations_sse2(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept {
  const int n = std::clamp(gaps, 1, kMaxSmoothnessNeighbours);
  const std::ptrdiff_t s = step;
#if defined(__SSE2__)
  for (std::ptrdiff_t half = 0; half < kAngleLanes; half += 4) {
    const auto l = [&](int k) noexcept { return _mm_loadu_ps(left + half - s * (k + 1)); };
    const auto r = [&](int k) noexcept { return _mm_loadu_ps(right + half + s * (k + 1)); };
    _mm_storeu_ps(&s_d[static_cast<std::size_t>(half)], side_deviation4(n, l, r));
  }
#else
  for (std::ptrdiff_t lane = 0; lane < kAngleLanes; ++lane) {
    s_d[static_cast<std::size_t>(lane)] = side_deviation1(n, [&](int k, bool is_right) noexcept {
      return is_right ? right[lane + s * (k + 1)] : left[lane - s * (k + 1)];
    });
  }
#endif
}

void angle_sums_scalar(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  sums.fill(0.0f);
  const int n = clamp_pairs(pairs);
  for (int k = 0; k < n; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
      const float ax = batch.ax[uk][lane], ay = batch.ay[uk][lane], az = batch.az[uk][lane];
      const float bx = batch.bx[uk][lane], by = batch.by[uk][lane], bz = batch.bz[uk][lane];
      const float norms2 = (ax * ax + ay * ay + az * az) * (bx * bx + by * by + bz * bz);
      const float dot = ax * bx + ay * by + az * bz;
      const float cosine = norms2 > 0.0f ? dot * inv_sqrt(norms2) : 1.0f;
      sums[lane] += fast_acos(cosine);
    }
  }
}

#if defined(__SSE2__)
namespace {

struct Sse2Constants {
  __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
  __m128 three_halves = _mm_set1_ps(1.5f), pi = _mm_set1_ps(kPi), sign = _mm_set1_ps(-0.0f);
  __m128 c0 = _mm_set1_ps(kC0), c1 = _mm_set1_ps(kC1), c2 = _mm_set1_ps(kC2), c3 = _mm_set1_ps(kC3);
};

// y * (1.5 - 0.5 v y y), the same operation order as inv_sqrt.
inline __m128 rsqrt_newton_sse2(__m128 v, const Sse2Constants& k) noexcept {
  const __m128 y = _mm_rsqrt_ps(v);
  return _mm_mul_ps(y, _mm_sub_ps(k.three_halves, _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(k.half, v), y), y)));
}

// The angle between a and b in four lanes: the operations of the scalar kernel (fast_acos of the cosine).
inline __m128 pair_angle_sse2(__m128 vax, __m128 vay, __m128 vaz, __m128 vbx, __m128 vby, __m128 vbz,
                              const Sse2Constants& k) noexcept {
  const __m128 na = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vax, vax), _mm_mul_ps(vay, vay)), _mm_mul_ps(vaz, vaz));
  const __m128 nb = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vbx, vbx), _mm_mul_ps(vby, vby)), _mm_mul_ps(vbz, vbz));
  const __m128 norms2 = _mm_mul_ps(na, nb);
  const __m128 dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vax, vbx), _mm_mul_ps(vay, vby)), _mm_mul_ps(vaz, vbz));
  const __m128 has_norm = _mm_cmpgt_ps(norms2, k.zero);
  // rsqrt of a zero norm (inf) is masked out: cosine 1.
  const __m128 cosine =
      _mm_or_ps(_mm_and_ps(has_norm, _mm_mul_ps(dot, rsqrt_newton_sse2(norms2, k))), _mm_andnot_ps(has_norm, k.one));
  const __m128 a = _mm_min_ps(k.one, _mm_andnot_ps(k.sign, cosine));
  const __m128 one_minus = _mm_sub_ps(k.one, a);
  const __m128 root = _mm_and_ps(_mm_cmpgt_ps(one_minus, k.zero), _mm_mul_ps(one_minus, rsqrt_newton_sse2(one_minus, k)));
  const __m128 poly =
      _mm_add_ps(k.c0, _mm_mul_ps(a, _mm_add_ps(k.c1, _mm_mul_ps(a, _mm_sub_ps(k.c2, _mm_mul_ps(k.c3, a))))));
  const __m128 r = _mm_mul_ps(root, poly);
  const __m128 negative = _mm_cmplt_ps(cosine, k.zero);
  return _mm_or_ps(_mm_and_ps(negative, _mm_sub_ps(k.pi, r)), _mm_andnot_ps(negative, r));
}

}  // namespace

void angle_sums_sse2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  const int n = clamp_pairs(pairs);
  const Sse2Constants k;
  for (std::size_t half_lane = 0; half_lane < static_cast<std::size_t>(kAngleLanes); half_lane += 4) {
    __m128 acc = k.zero;
    for (int p = 0; p < n; ++p) {
      const auto up = static_cast<std::size_t>(p);
      acc = _mm_add_ps(acc, pair_angle_sse2(_mm_load_ps(&batch.ax[up][half_lane]), _mm_load_ps(&batch.ay[up][half_lane]),
                                            _mm_load_ps(&batch.az[up][half_lane]), _mm_load_ps(&batch.bx[up][half_lane]),
                                            _mm_load_ps(&batch.by[up][half_lane]), _mm_load_ps(&batch.bz[up][half_lane]), k));
    }
    _mm_storeu_ps(&sums[half_lane], acc);
  }
}

void run_angle_sums_sse2(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept {
  const int n = clamp_pairs(pairs);
  const Sse2Constants k;
  for (std::ptrdiff_t half_lane = 0; half_lane < kAngleLanes; half_lane += 4) {
    const float* x = v.x + half_lane;
    const float* y = v.y + half_lane;
    const float* z = v.z + half_lane;
    const __m128 cx = _mm_loadu_ps(x), cy = _mm_loadu_ps(y), cz = _mm_loadu_ps(z);
    __m128 acc = k.zero;
    for (int p = 0; p < n; ++p) {
      const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(step) * (p + 1);
      acc = _mm_add_ps(acc, pair_angle_sse2(_mm_sub_ps(_mm_loadu_ps(x - off), cx), _mm_sub_ps(_mm_loadu_ps(y - off), cy),
                                            _mm_sub_ps(_mm_loadu_ps(z - off), cz), _mm_sub_ps(_mm_loadu_ps(x + off), cx),
                                            _mm_sub_ps(_mm_loadu_ps(y + off), cy), _mm_sub_ps(_mm_loadu_ps(z + off), cz), k));
    }
    _mm_storeu_ps(&sums[static_cast<std::size_t>(half_lane)], acc);
  }
}
#else
void angle_sums_sse2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  angle_sums_scalar(batch, pairs, sums);
}

void run_angle_sums_sse2(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept {
  const int n = clamp_pairs(pairs);
  AngleBatch batch{};
  for (int p = 0; p < n; ++p) {
    const auto up = static_cast<std::size_t>(p);
    const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(step) * (p + 1);
    for (std::ptrdiff_t lane = 0; lane < kAngleLanes; ++lane) {
      const auto ul = static_cast<std::size_t>(lane);
      batch.ax[up][ul] = v.x[lane - off] - v.x[lane];
      batch.ay[up][ul] = v.y[lane - off] - v.y[lane];
      batch.az[up][ul] = v.z[lane - off] - v.z[lane];
      batch.bx[up][ul] = v.x[lane + off] - v.x[lane];
      batch.by[up][ul] = v.y[lane + off] - v.y[lane];
      batch.bz[up][ul] = v.z[lane + off] - v.z[lane];
    }
  }
  angle_sums_scalar(batch, n, sums);
}
#endif

unsigned run_angle_candidates_sse2(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept {
  AngleSums sums;
  run_angle_sums_sse2(v, step, pairs, sums);
  unsigned bits = 0;
#if defined(__SSE2__)
  const __m128 pi = _mm_set1_ps(kPi), count = _mm_set1_ps(static_cast<float>(pairs));
  const __m128 limit = _mm_set1_ps(threshold_rad);
  for (std::size_t half = 0; half < sums.size(); half += 4) {
    const __m128 term = _mm_sub_ps(pi, _mm_div_ps(_mm_loadu_ps(sums.data() + half), count));
    bits |= static_cast<unsigned>(_mm_movemask_ps(_mm_cmplt_ps(term, limit))) << half;
  }
#else
  for (std::size_t lane = 0; lane < sums.size(); ++lane) {
    if (kPi - sums[lane] / static_cast<float>(pairs) < threshold_rad) bits |= 1u << lane;
  }
#endif
  return bits;
}

void gathered_angle_sums_sse2(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept {
  AngleBatch filled;
  const int n = clamp_pairs(most);
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
    const auto c = static_cast<std::size_t>(batch.centre[lane]);
    const float cx = v.x[c], cy = v.y[c], cz = v.z[c];
    const int used = std::min(clamp_pairs(batch.pairs[lane]), n);
    for (int k = 0; k < n; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      if (k < used) {
        const auto l = static_cast<std::size_t>(batch.left[uk][lane]), r = static_cast<std::size_t>(batch.right[uk][lane]);
        filled.ax[uk][lane] = v.x[l] - cx;
        filled.ay[uk][lane] = v.y[l] - cy;
        filled.az[uk][lane] = v.z[l] - cz;
        filled.bx[uk][lane] = v.x[r] - cx;
        filled.by[uk][lane] = v.y[r] - cy;
        filled.bz[uk][lane] = v.z[r] - cz;
      } else {
        filled.ax[uk][lane] = filled.ay[uk][lane] = filled.az[uk][lane] = 0.0f;
        filled.bx[uk][lane] = filled.by[uk][lane] = filled.bz[uk][lane] = 0.0f;
      }
    }
  }
  angle_sums_sse2(filled, n, sums);
}

#if defined(DRIVABLE_HAVE_AVX2_KERNEL)
namespace {

// The SSE2 constants and operations eight lanes wide. No FMA (not enabled by this target), so every product is
// rounded as in SSE2.
struct Avx2Constants {
  __m256 zero, one, half, three_halves, pi, sign, c0, c1, c2, c3;
};

__attribute__((target("avx2"))) inline Avx2Constants avx2_constants() noexcept {
  return Avx2Constants{_mm256_setzero_ps(),   _mm256_set1_ps(1.0f), _mm256_set1_ps(0.5f), _mm256_set1_ps(1.5f),
                       _mm256_set1_ps(kPi),   _mm256_set1_ps(-0.0f), _mm256_set1_ps(kC0), _mm256_set1_ps(kC1),
                       _mm256_set1_ps(kC2),   _mm256_set1_ps(kC3)};
}

// y * (1.5 - 0.5 v y y), as inv_sqrt.
__attribute__((target("avx2"))) inline __m256 rsqrt_newton_avx2(__m256 v, const Avx2Constants& k) noexcept {
  const __m256 y = _mm256_rsqrt_ps(v);
  return _mm256_mul_ps(y, _mm256_sub_ps(k.three_halves, _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(k.half, v), y), y)));
}

__attribute__((target("avx2"))) inline __m256 pair_angle_avx2(__m256 vax, __m256 vay, __m256 vaz, __m256 vbx,
                                                               __m256 vby, __m256 vbz, const Avx2Constants& k) noexcept {
  const __m256 na = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vax, vax), _mm256_mul_ps(vay, vay)), _mm256_mul_ps(vaz, vaz));
  const __m256 nb = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vbx, vbx), _mm256_mul_ps(vby, vby)), _mm256_mul_ps(vbz, vbz));
  const __m256 norms2 = _mm256_mul_ps(na, nb);
  const __m256 dot = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vax, vbx), _mm256_mul_ps(vay, vby)), _mm256_mul_ps(vaz, vbz));
  const __m256 has_norm = _mm256_cmp_ps(norms2, k.zero, _CMP_GT_OQ);
  const __m256 cosine = _mm256_or_ps(_mm256_and_ps(has_norm, _mm256_mul_ps(dot, rsqrt_newton_avx2(norms2, k))),
                                     _mm256_andnot_ps(has_norm, k.one));
  const __m256 a = _mm256_min_ps(k.one, _mm256_andnot_ps(k.sign, cosine));
  const __m256 one_minus = _mm256_sub_ps(k.one, a);
  const __m256 root = _mm256_and_ps(_mm256_cmp_ps(one_minus, k.zero, _CMP_GT_OQ),
                                    _mm256_mul_ps(one_minus, rsqrt_newton_avx2(one_minus, k)));
  const __m256 poly = _mm256_add_ps(
      k.c0, _mm256_mul_ps(a, _mm256_add_ps(k.c1, _mm256_mul_ps(a, _mm256_sub_ps(k.c2, _mm256_mul_ps(k.c3, a))))));
  const __m256 r = _mm256_mul_ps(root, poly);
  const __m256 negative = _mm256_cmp_ps(cosine, k.zero, _CMP_LT_OQ);
  return _mm256_or_ps(_mm256_and_ps(negative, _mm256_sub_ps(k.pi, r)), _mm256_andnot_ps(negative, r));
}

}  // namespace

__attribute__((target("avx2"))) void angle_sums_avx2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  const int n = clamp_pairs(pairs);
  const Avx2Constants k = avx2_constants();
  __m256 acc = k.zero;
  for (int p = 0; p < n; ++p) {
    const auto up = static_cast<std::size_t>(p);
    acc = _mm256_add_ps(acc, pair_angle_avx2(_mm256_load_ps(batch.ax[up].data()), _mm256_load_ps(batch.ay[up].data()),
                                             _mm256_load_ps(batch.az[up].data()), _mm256_load_ps(batch.bx[up].data()),
                                             _mm256_load_ps(batch.by[up].data()), _mm256_load_ps(batch.bz[up].data()), k));
  }
  _mm256_storeu_ps(sums.data(), acc);
}

// The batch kernel with the vectors formed from gathered coordinates: per pair the six differences of fill_lane
// (masked to +0 beyond a lane's pair count, as clear_lane stores), then the operations of angle_sums_avx2.
__attribute__((target("avx2"))) void gathered_angle_sums_avx2(const RunCoordinates& v, const IndexBatch& batch,
                                                              int most, AngleSums& sums) noexcept {
  const int n = clamp_pairs(most);
  const Avx2Constants k = avx2_constants();
  const __m256i centre = _mm256_load_si256(reinterpret_cast<const __m256i*>(batch.centre.data()));
  const __m256 cx = _mm256_i32gather_ps(v.x, centre, 4), cy = _mm256_i32gather_ps(v.y, centre, 4);
  const __m256 cz = _mm256_i32gather_ps(v.z, centre, 4);
  const __m256i pairs = _mm256_load_si256(reinterpret_cast<const __m256i*>(batch.pairs.data()));
  __m256 acc = k.zero;
  for (int p = 0; p < n; ++p) {
    const auto up = static_cast<std::size_t>(p);
    const __m256 used = _mm256_castsi256_ps(_mm256_cmpgt_epi32(pairs, _mm256_set1_epi32(p)));
    const __m256i li = _mm256_load_si256(reinterpret_cast<const __m256i*>(batch.left[up].data()));
    const __m256i ri = _mm256_load_si256(reinterpret_cast<const __m256i*>(batch.right[up].data()));
    // Lanes past their pair count load nothing (their indices may be stale) and become zero vectors.
    const __m256 ax = _mm256_and_ps(used, _mm256_sub_ps(_mm256_mask_i32gather_ps(k.zero, v.x, li, used, 4), cx));
    const __m256 ay = _mm256_and_ps(used, _mm256_sub_ps(_mm256_mask_i32gather_ps(k.zero, v.y, li, used, 4), cy));
    const __m256 az = _mm256_and_ps(used, _mm256_sub_ps(_mm256_mask_i32gather_ps(k.zero, v.z, li, used, 4), cz));
    const __m256 bx = _mm256_and_ps(used, _mm256_sub_ps(_mm256_mask_i32gather_ps(k.zero, v.x, ri, used, 4), cx));
    const __m256 by = _mm256_and_ps(used, _mm256_sub_ps(_mm256_mask_i32gather_ps(k.zero, v.y, ri, used, 4), cy));
    const __m256 bz = _mm256_and_ps(used, _mm256_sub_ps(_mm256_mask_i32gather_ps(k.zero, v.z, ri, used, 4), cz));
    acc = _mm256_add_ps(acc, pair_angle_avx2(ax, ay, az, bx, by, bz, k));
  }
  _mm256_storeu_ps(sums.data(), acc);
}

// The run kernel's sums in one register.
static __attribute__((target("avx2"))) inline __m256 run_sums_avx2(const RunCoordinates& v, int step, int pairs) noexcept {
  const int n = clamp_pairs(pairs);
  const Avx2Constants k = avx2_constants();
  const __m256 cx = _mm256_loadu_ps(v.x), cy = _mm256_loadu_ps(v.y), cz = _mm256_loadu_ps(v.z);
  __m256 acc = k.zero;
  for (int p = 0; p < n; ++p) {
    const std::ptrdiff_t off = static_cast<std::ptrdiff_t>(step) * (p + 1);
    acc = _mm256_add_ps(
        acc, pair_angle_avx2(_mm256_sub_ps(_mm256_loadu_ps(v.x - off), cx), _mm256_sub_ps(_mm256_loadu_ps(v.y - off), cy),
                             _mm256_sub_ps(_mm256_loadu_ps(v.z - off), cz), _mm256_sub_ps(_mm256_loadu_ps(v.x + off), cx),
                             _mm256_sub_ps(_mm256_loadu_ps(v.y + off), cy), _mm256_sub_ps(_mm256_loadu_ps(v.z + off), cz), k));
  }
  return acc;
}

__attribute__((target("avx2"))) void run_angle_sums_avx2(const RunCoordinates& v, int step, int pairs,
                                                         AngleSums& sums) noexcept {
  _mm256_storeu_ps(sums.data(), run_sums_avx2(v, step, pairs));
}

__attribute__((target("avx2"))) unsigned run_angle_candidates_avx2(const RunCoordinates& v, int step, int pairs,
                                                                   float threshold_rad) noexcept {
  const __m256 term = _mm256_sub_ps(_mm256_set1_ps(kPi),
                                    _mm256_div_ps(run_sums_avx2(v, step, pairs), _mm256_set1_ps(static_cast<float>(pairs))));
  return static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(term, _mm256_set1_ps(threshold_rad), _CMP_LT_OQ)));
}

// side_deviation4 eight lanes wide (division and square root are correctly rounded in AVX as in SSE2), for a gap
// count known at compile time: the loops unroll completely, so the kernel is the loads and arithmetic (the loop
// control was half of the generic kernel's instructions). The same operations in the same order for every count.
namespace {

template <int kGaps>
__attribute__((target("avx2"))) void side_deviations_avx2_fixed(const float* left, const float* right, std::ptrdiff_t s,
                                                                AngleSums& s_d) noexcept {
  const __m256 vcount = _mm256_set1_ps(static_cast<float>(kGaps));
  __m256 sum_l = _mm256_setzero_ps(), sum_r = _mm256_setzero_ps();
#pragma GCC unroll 32
  for (int k = 0; k < kGaps; ++k) {
    sum_l = _mm256_add_ps(sum_l, _mm256_loadu_ps(left - s * (k + 1)));
    sum_r = _mm256_add_ps(sum_r, _mm256_loadu_ps(right + s * (k + 1)));
  }
  const __m256 mean_l = _mm256_div_ps(sum_l, vcount), mean_r = _mm256_div_ps(sum_r, vcount);
  __m256 acc_l = _mm256_setzero_ps(), acc_r = _mm256_setzero_ps();
#pragma GCC unroll 32
  for (int k = 0; k < kGaps; ++k) {
    const __m256 dl = _mm256_sub_ps(_mm256_loadu_ps(left - s * (k + 1)), mean_l);
    const __m256 dr = _mm256_sub_ps(_mm256_loadu_ps(right + s * (k + 1)), mean_r);
    acc_l = _mm256_add_ps(acc_l, _mm256_mul_ps(dl, dl));
    acc_r = _mm256_add_ps(acc_r, _mm256_mul_ps(dr, dr));
  }
  _mm256_storeu_ps(s_d.data(), _mm256_sqrt_ps(_mm256_min_ps(_mm256_div_ps(acc_l, vcount), _mm256_div_ps(acc_r, vcount))));
}

using SideDeviationsKernel = void (*)(const float*, const float*, std::ptrdiff_t, AngleSums&) noexcept;

// kFixedSideDeviations[n - 1]: the kernel for n gaps, n in [1, kMaxSmoothnessNeighbours].
template <std::size_t... kIndex>
constexpr std::array<SideDeviationsKernel, sizeof...(kIndex)> fixed_side_deviation_kernels(
    std::index_sequence<kIndex...>) noexcept {
  return {&side_deviations_avx2_fixed<static_cast<int>(kIndex) + 1>...};
}
constexpr auto kFixedSideDeviations =
    fixed_side_deviation_kernels(std::make_index_sequence<static_cast<std::size_t>(kMaxSmoothnessNeighbours)>());

}  // namespace

__attribute__((target("avx2"))) void run_side_deviations_avx2(const float* left, const float* right, int step, int gaps,
                                                              AngleSums& s_d) noexcept {
  const int n = std::clamp(gaps, 1, kMaxSmoothnessNeighbours);
  kFixedSideDeviations[static_cast<std::size_t>(n - 1)](left, right, step, s_d);
}

namespace {

// All-ones lanes where gap k counts (k < the lane's count).
__attribute__((target("avx2"))) inline __m256 gap_counts_avx2(int k, __m256i count) noexcept {
  return _mm256_castsi256_ps(_mm256_cmpgt_epi32(count, _mm256_set1_epi32(k)));
}

// acc / f, or +inf in the lanes with fewer than two gaps (the division by a count of 0 or 1 is replaced).
__attribute__((target("avx2"))) inline __m256 counted_variance_avx2(__m256 acc, __m256 f, __m256i count) noexcept {
  const __m256 few = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(2), count));
  return _mm256_or_ps(_mm256_and_ps(few, _mm256_set1_ps(std::numeric_limits<float>::infinity())),
                      _mm256_andnot_ps(few, _mm256_div_ps(acc, f)));
}

}  // namespace

// side_deviations_counted_sse2 eight lanes wide: the same masks, operations and order per lane.
__attribute__((target("avx2"))) void side_deviations_counted_avx2(const GapBatch& batch, const GapCounts& left_gaps,
                                                                  const GapCounts& right_gaps, AngleSums& s_d) noexcept {
  GapCounts nl{}, nr{};
  const int most = clamp_gap_counts(left_gaps, right_gaps, nl, nr);
  const __m256i count_l = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(nl.data()));
  const __m256i count_r = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(nr.data()));
  const __m256 fl = _mm256_cvtepi32_ps(count_l), fr = _mm256_cvtepi32_ps(count_r);
  // Gap k of a lane counts while k < its count: masked to +0, which leaves both sums exactly as they were.
  __m256 sum_l = _mm256_setzero_ps(), sum_r = _mm256_setzero_ps();
  for (int k = 0; k < most; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    sum_l = _mm256_add_ps(sum_l, _mm256_and_ps(gap_counts_avx2(k, count_l), _mm256_load_ps(batch.left[uk].data())));
    sum_r = _mm256_add_ps(sum_r, _mm256_and_ps(gap_counts_avx2(k, count_r), _mm256_load_ps(batch.right[uk].data())));
  }
  const __m256 mean_l = _mm256_div_ps(sum_l, fl), mean_r = _mm256_div_ps(sum_r, fr);
  __m256 acc_l = _mm256_setzero_ps(), acc_r = _mm256_setzero_ps();
  for (int k = 0; k < most; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const __m256 dl = _mm256_sub_ps(_mm256_load_ps(batch.left[uk].data()), mean_l);
    const __m256 dr = _mm256_sub_ps(_mm256_load_ps(batch.right[uk].data()), mean_r);
    acc_l = _mm256_add_ps(acc_l, _mm256_and_ps(gap_counts_avx2(k, count_l), _mm256_mul_ps(dl, dl)));
    acc_r = _mm256_add_ps(acc_r, _mm256_and_ps(gap_counts_avx2(k, count_r), _mm256_mul_ps(dr, dr)));
  }
  // std::min(l, r) as written (r < l ? r : l), also for NaN.
  const __m256 vl = counted_variance_avx2(acc_l, fl, count_l), vr = counted_variance_avx2(acc_r, fr, count_r);
  const __m256 right_less = _mm256_cmp_ps(vr, vl, _CMP_LT_OQ);
  _mm256_storeu_ps(s_d.data(), _mm256_sqrt_ps(_mm256_or_ps(_mm256_and_ps(right_less, vr), _mm256_andnot_ps(right_less, vl))));
}

bool avx2_available() noexcept { return kAvx2; }

void angle_sums(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  if (kAvx2) {
    angle_sums_avx2(batch, pairs, sums);
  } else {
    angle_sums_sse2(batch, pairs, sums);
  }
}

void gathered_angle_sums(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept {
  if (kAvx2) {
    gathered_angle_sums_avx2(v, batch, most, sums);
  } else {
    gathered_angle_sums_sse2(v, batch, most, sums);
  }
}

void run_angle_sums(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept {
  if (kAvx2) {
    run_angle_sums_avx2(v, step, pairs, sums);
  } else {
    run_angle_sums_sse2(v, step, pairs, sums);
  }
}

unsigned run_angle_candidates(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept {
  return kAvx2 ? run_angle_candidates_avx2(v, step, pairs, threshold_rad)
               : run_angle_candidates_sse2(v, step, pairs, threshold_rad);
}

void run_side_deviations(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept {
  if (kAvx2) {
    run_side_deviations_avx2(left, right, step, gaps, s_d);
  } else {
    run_side_deviations_sse2(left, right, step, gaps, s_d);
  }
}
#else
void angle_sums_avx2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  angle_sums_sse2(batch, pairs, sums);
}
void gathered_angle_sums_avx2(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept {
  gathered_angle_sums_sse2(v, batch, most, sums);
}
void gathered_angle_sums(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept {
  gathered_angle_sums_sse2(v, batch, most, sums);
}
void side_deviations_counted_avx2(const GapBatch& batch, const GapCounts& left_gaps, const GapCounts& right_gaps,
                                  AngleSums& s_d) noexcept {
  side_deviations_counted_sse2(batch, left_gaps, right_gaps, s_d);
}
void run_angle_sums_avx2(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept {
  run_angle_sums_sse2(v, step, pairs, sums);
}
void run_side_deviations_avx2(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept {
  run_side_deviations_sse2(left, right, step, gaps, s_d);
}
unsigned run_angle_candidates_avx2(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept {
  return run_angle_candidates_sse2(v, step, pairs, threshold_rad);
}
unsigned run_angle_candidates(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept {
  return run_angle_candidates_sse2(v, step, pairs, threshold_rad);
}
bool avx2_available() noexcept { return false; }
void angle_sums(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept { angle_sums_sse2(batch, pairs, sums); }
void run_angle_sums(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept {
  run_angle_sums_sse2(v, step, pairs, sums);
}
void run_side_deviations(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept {
  run_side_deviations_sse2(left, right, step, gaps, s_d);
}
#endif

}  // namespace drivable::pipeline
