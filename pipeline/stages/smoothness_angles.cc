#include "pipeline/stages/smoothness_angles.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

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

void side_deviations(const GapBatch& batch, int gaps, AngleSums& s_d) noexcept {
  const int n = std::clamp(gaps, 1, kMaxSmoothnessNeighbours);
  const auto count = static_cast<float>(n);
  // Per lane the additions run in the order of the one-pixel gap_variance; sqrt and division are correctly rounded
  // in SSE2 as in scalar code, and min differs from std::min only for NaN (not produced here).
#if defined(__SSE2__)
  const __m128 vcount = _mm_set1_ps(count);
  for (std::size_t half = 0; half < static_cast<std::size_t>(kAngleLanes); half += 4) {
    __m128 sum_l = _mm_setzero_ps(), sum_r = _mm_setzero_ps();
    for (int k = 0; k < n; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      sum_l = _mm_add_ps(sum_l, _mm_load_ps(&batch.left[uk][half]));
      sum_r = _mm_add_ps(sum_r, _mm_load_ps(&batch.right[uk][half]));
    }
    const __m128 mean_l = _mm_div_ps(sum_l, vcount), mean_r = _mm_div_ps(sum_r, vcount);
    __m128 acc_l = _mm_setzero_ps(), acc_r = _mm_setzero_ps();
    for (int k = 0; k < n; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const __m128 dl = _mm_sub_ps(_mm_load_ps(&batch.left[uk][half]), mean_l);
      const __m128 dr = _mm_sub_ps(_mm_load_ps(&batch.right[uk][half]), mean_r);
      acc_l = _mm_add_ps(acc_l, _mm_mul_ps(dl, dl));
      acc_r = _mm_add_ps(acc_r, _mm_mul_ps(dr, dr));
    }
    const __m128 var = _mm_min_ps(_mm_div_ps(acc_l, vcount), _mm_div_ps(acc_r, vcount));
    _mm_storeu_ps(&s_d[half], _mm_sqrt_ps(var));
  }
#else
  for (std::size_t lane = 0; lane < static_cast<std::size_t>(kAngleLanes); ++lane) {
    float sum_l = 0.0f, sum_r = 0.0f;
    for (int k = 0; k < n; ++k) {
      sum_l += batch.left[static_cast<std::size_t>(k)][lane];
      sum_r += batch.right[static_cast<std::size_t>(k)][lane];
    }
    const float mean_l = sum_l / count, mean_r = sum_r / count;
    float acc_l = 0.0f, acc_r = 0.0f;
    for (int k = 0; k < n; ++k) {
      const float dl = batch.left[static_cast<std::size_t>(k)][lane] - mean_l;
      const float dr = batch.right[static_cast<std::size_t>(k)][lane] - mean_r;
      acc_l += dl * dl;
      acc_r += dr * dr;
    }
    s_d[lane] = std::sqrt(std::min(acc_l / count, acc_r / count));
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
void angle_sums_sse2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  const int n = clamp_pairs(pairs);
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
  const __m128 three_halves = _mm_set1_ps(1.5f), pi = _mm_set1_ps(kPi), sign = _mm_set1_ps(-0.0f);
  const __m128 c0 = _mm_set1_ps(kC0), c1 = _mm_set1_ps(kC1), c2 = _mm_set1_ps(kC2), c3 = _mm_set1_ps(kC3);
  // y * (1.5 - 0.5 v y y), the same operation order as inv_sqrt.
  const auto rsqrt = [&](__m128 v) noexcept {
    const __m128 y = _mm_rsqrt_ps(v);
    return _mm_mul_ps(y, _mm_sub_ps(three_halves, _mm_mul_ps(_mm_mul_ps(_mm_mul_ps(half, v), y), y)));
  };
  for (std::size_t half_lane = 0; half_lane < static_cast<std::size_t>(kAngleLanes); half_lane += 4) {
    __m128 acc = zero;
    for (int k = 0; k < n; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      const __m128 vax = _mm_load_ps(&batch.ax[uk][half_lane]), vay = _mm_load_ps(&batch.ay[uk][half_lane]);
      const __m128 vaz = _mm_load_ps(&batch.az[uk][half_lane]), vbx = _mm_load_ps(&batch.bx[uk][half_lane]);
      const __m128 vby = _mm_load_ps(&batch.by[uk][half_lane]), vbz = _mm_load_ps(&batch.bz[uk][half_lane]);
      const __m128 na = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vax, vax), _mm_mul_ps(vay, vay)), _mm_mul_ps(vaz, vaz));
      const __m128 nb = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vbx, vbx), _mm_mul_ps(vby, vby)), _mm_mul_ps(vbz, vbz));
      const __m128 norms2 = _mm_mul_ps(na, nb);
      const __m128 dot = _mm_add_ps(_mm_add_ps(_mm_mul_ps(vax, vbx), _mm_mul_ps(vay, vby)), _mm_mul_ps(vaz, vbz));
      const __m128 has_norm = _mm_cmpgt_ps(norms2, zero);
      // rsqrt of a zero norm (inf) is masked out: cosine 1.
      const __m128 cosine = _mm_or_ps(_mm_and_ps(has_norm, _mm_mul_ps(dot, rsqrt(norms2))), _mm_andnot_ps(has_norm, one));
      const __m128 a = _mm_min_ps(one, _mm_andnot_ps(sign, cosine));
      const __m128 one_minus = _mm_sub_ps(one, a);
      const __m128 root = _mm_and_ps(_mm_cmpgt_ps(one_minus, zero), _mm_mul_ps(one_minus, rsqrt(one_minus)));
      const __m128 poly = _mm_add_ps(c0, _mm_mul_ps(a, _mm_add_ps(c1, _mm_mul_ps(a, _mm_sub_ps(c2, _mm_mul_ps(c3, a))))));
      const __m128 r = _mm_mul_ps(root, poly);
      const __m128 negative = _mm_cmplt_ps(cosine, zero);
      acc = _mm_add_ps(acc, _mm_or_ps(_mm_and_ps(negative, _mm_sub_ps(pi, r)), _mm_andnot_ps(negative, r)));
    }
    _mm_storeu_ps(&sums[half_lane], acc);
  }
}
#else
void angle_sums_sse2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  angle_sums_scalar(batch, pairs, sums);
}
#endif

#if defined(DRIVABLE_HAVE_AVX2_KERNEL)
namespace {
// y * (1.5 - 0.5 v y y), as inv_sqrt.
__attribute__((target("avx2"))) inline __m256 rsqrt_newton_avx2(__m256 v, __m256 three_halves, __m256 half) noexcept {
  const __m256 y = _mm256_rsqrt_ps(v);
  return _mm256_mul_ps(y, _mm256_sub_ps(three_halves, _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(half, v), y), y)));
}
}  // namespace

// The SSE2 kernel eight lanes wide. No FMA (not enabled by this target), so every product is rounded as in SSE2.
__attribute__((target("avx2"))) void angle_sums_avx2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  const int n = clamp_pairs(pairs);
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f), half = _mm256_set1_ps(0.5f);
  const __m256 three_halves = _mm256_set1_ps(1.5f), pi = _mm256_set1_ps(kPi), sign = _mm256_set1_ps(-0.0f);
  const __m256 c0 = _mm256_set1_ps(kC0), c1 = _mm256_set1_ps(kC1), c2 = _mm256_set1_ps(kC2), c3 = _mm256_set1_ps(kC3);
  __m256 acc = zero;
  for (int k = 0; k < n; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const __m256 vax = _mm256_load_ps(batch.ax[uk].data()), vay = _mm256_load_ps(batch.ay[uk].data());
    const __m256 vaz = _mm256_load_ps(batch.az[uk].data()), vbx = _mm256_load_ps(batch.bx[uk].data());
    const __m256 vby = _mm256_load_ps(batch.by[uk].data()), vbz = _mm256_load_ps(batch.bz[uk].data());
    const __m256 na = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vax, vax), _mm256_mul_ps(vay, vay)), _mm256_mul_ps(vaz, vaz));
    const __m256 nb = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vbx, vbx), _mm256_mul_ps(vby, vby)), _mm256_mul_ps(vbz, vbz));
    const __m256 norms2 = _mm256_mul_ps(na, nb);
    const __m256 dot = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(vax, vbx), _mm256_mul_ps(vay, vby)), _mm256_mul_ps(vaz, vbz));
    const __m256 has_norm = _mm256_cmp_ps(norms2, zero, _CMP_GT_OQ);
    const __m256 cosine =
        _mm256_or_ps(_mm256_and_ps(has_norm, _mm256_mul_ps(dot, rsqrt_newton_avx2(norms2, three_halves, half))), _mm256_andnot_ps(has_norm, one));
    const __m256 a = _mm256_min_ps(one, _mm256_andnot_ps(sign, cosine));
    const __m256 one_minus = _mm256_sub_ps(one, a);
    const __m256 root =
        _mm256_and_ps(_mm256_cmp_ps(one_minus, zero, _CMP_GT_OQ), _mm256_mul_ps(one_minus, rsqrt_newton_avx2(one_minus, three_halves, half)));
    const __m256 poly = _mm256_add_ps(
        c0, _mm256_mul_ps(a, _mm256_add_ps(c1, _mm256_mul_ps(a, _mm256_sub_ps(c2, _mm256_mul_ps(c3, a))))));
    const __m256 r = _mm256_mul_ps(root, poly);
    const __m256 negative = _mm256_cmp_ps(cosine, zero, _CMP_LT_OQ);
    acc = _mm256_add_ps(acc, _mm256_or_ps(_mm256_and_ps(negative, _mm256_sub_ps(pi, r)), _mm256_andnot_ps(negative, r)));
  }
  _mm256_storeu_ps(sums.data(), acc);
}

bool avx2_available() noexcept { return kAvx2; }

void angle_sums(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  if (kAvx2) {
    angle_sums_avx2(batch, pairs, sums);
  } else {
    angle_sums_sse2(batch, pairs, sums);
  }
}
#else
void angle_sums_avx2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept {
  angle_sums_sse2(batch, pairs, sums);
}
bool avx2_available() noexcept { return false; }
void angle_sums(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept { angle_sums_sse2(batch, pairs, sums); }
#endif

}  // namespace drivable::pipeline
