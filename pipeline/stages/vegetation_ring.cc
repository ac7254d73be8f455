#include "pipeline/stages/vegetation_ring.h"

#include <emmintrin.h>
#include <immintrin.h>

#include <bit>
#include <cstring>

namespace drivable::pipeline {

namespace {

// |v|: the sign bit cleared, as std::abs does for a float.
inline __m128 abs_ps(__m128 v) noexcept { return _mm_andnot_ps(_mm_set1_ps(-0.0f), v); }

// The four lanes of a compare result (all ones / zero) as bytes 1 / 0 at out[0..4).
inline void store_flags(__m128 m, uint8_t* out) noexcept {
  const __m128i words = _mm_packs_epi32(_mm_castps_si128(m), _mm_castps_si128(m));
  const __m128i bytes = _mm_and_si128(_mm_packs_epi16(words, words), _mm_set1_epi8(1));
  const int v = _mm_cvtsi128_si32(bytes);
  std::memcpy(out, &v, 4);
}

bool detect_avx2() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
}
// Resolved once at load time, so the hot path reads a constant.
const bool kAvx2 = detect_avx2();

// The AVX2 forms: the same operations as the SSE2 ones on eight lanes (AVX2 has no FMA of its own: none is made).
__attribute__((target("avx2"))) int gather_ring_avx2(const float* range_row, const float* z_row,
                                                       const int32_t* cell_row, int cols, int32_t first_pixel,
                                                       int32_t* pixel, float* z, float* range) noexcept {
  int n = 0, c = 0;
  const __m256 zero = _mm256_setzero_ps();
  const __m256i no_cell = _mm256_set1_epi32(-1);
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  for (; c + 8 <= cols; c += 8) {
    const __m256 r = _mm256_loadu_ps(range_row + c);
    const __m256i cell = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cell_row + c));
    const __m256 ok = _mm256_and_ps(_mm256_cmp_ps(r, zero, _CMP_GT_OQ),
                                    _mm256_castsi256_ps(_mm256_cmpgt_epi32(cell, no_cell)));
    const int mask = _mm256_movemask_ps(ok);
    if (mask == 0) continue;
    if (mask == 0xFF) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(pixel + n),
                          _mm256_add_epi32(_mm256_set1_epi32(first_pixel + c), lanes));
      _mm256_storeu_ps(z + n, _mm256_loadu_ps(z_row + c));
      _mm256_storeu_ps(range + n, r);
      n += 8;
      continue;
    }
    for (int k = 0; k < 8; ++k) {
      if ((mask >> k & 1) != 0) {
        pixel[n] = first_pixel + c + k;
        z[n] = z_row[c + k];
        range[n] = range_row[c + k];
        ++n;
      }
    }
  }
  // The last columns (fewer than eight): the SSE2 form, its output after these.
  return n + gather_ring_sse2(range_row + c, z_row + c, cell_row + c, cols - c, first_pixel + c, pixel + n, z + n,
                              range + n);
}

__attribute__((target("avx2"))) int find_jumps_avx2(const float* z, const float* range, int n, const JumpTest& test,
                                                      int32_t* jump_at) noexcept {
  int count = 0, k = 1;
  const __m256 half = _mm256_set1_ps(0.5f), zero = _mm256_setzero_ps();
  const __m256 scale = _mm256_set1_ps(test.noise_scale), height = _mm256_set1_ps(test.sensor_height_m);
  const __m256 jump = _mm256_set1_ps(test.jump_m), sign = _mm256_set1_ps(-0.0f);
  for (; k + 8 <= n - 1; k += 8) {
    const __m256 zm = _mm256_loadu_ps(z + k);
    const __m256 mid = _mm256_mul_ps(half, _mm256_add_ps(_mm256_loadu_ps(z + k - 1), _mm256_loadu_ps(z + k + 1)));
    const __m256 r = _mm256_loadu_ps(range + k);
    const __m256 noise = _mm256_mul_ps(scale, _mm256_max_ps(zero, _mm256_sub_ps(height, zm)));
    const __m256 lhs = _mm256_mul_ps(_mm256_andnot_ps(sign, _mm256_sub_ps(zm, mid)), r);
    const __m256 rhs = _mm256_max_ps(noise, _mm256_mul_ps(jump, r));
    auto mask = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(lhs, rhs, _CMP_GT_OQ)));
    while (mask != 0) {
      jump_at[count++] = k + std::countr_zero(mask);
      mask &= mask - 1;
    }
  }
  // The rest: the SSE2 form over returns k-1.., its indices shifted back.
  const int first = count;
  count += find_jumps_sse2(z + k - 1, range + k - 1, n - (k - 1), test, jump_at + count);
  for (int j = first; j < count; ++j) jump_at[j] += k - 1;
  return count;
}

}  // namespace

bool ring_kernels_use_avx2() noexcept { return kAvx2; }

int gather_ring(const float* range_row, const float* z_row, const int32_t* cell_row, int cols, int32_t first_pixel,
                int32_t* pixel, float* z, float* range) noexcept {
  if (kAvx2) return gather_ring_avx2(range_row, z_row, cell_row, cols, first_pixel, pixel, z, range);
  return gather_ring_sse2(range_row, z_row, cell_row, cols, first_pixel, pixel, z, range);
}

int find_jumps(const float* z, const float* range, int n, const JumpTest& test, int32_t* jump_at) noexcept {
  if (kAvx2) return find_jumps_avx2(z, range, n, test, jump_at);
  return find_jumps_sse2(z, range, n, test, jump_at);
}

int gather_ring_sse2(const float* range_row, const float* z_row, const int32_t* cell_row, int cols,
                     int32_t first_pixel, int32_t* pixel, float* z, float* range) noexcept {
  int n = 0, c = 0;
  const __m128 zero = _mm_setzero_ps();
  const __m128i no_cell = _mm_set1_epi32(-1);
  const __m128i lanes = _mm_setr_epi32(0, 1, 2, 3);
  const auto take = [&](int col) noexcept {
    pixel[n] = first_pixel + col;
    z[n] = z_row[col];
    range[n] = range_row[col];
    ++n;
  };
  for (; c + 4 <= cols; c += 4) {
    const __m128 r = _mm_loadu_ps(range_row + c);
    const __m128i cell = _mm_loadu_si128(reinterpret_cast<const __m128i*>(cell_row + c));
    const __m128 ok = _mm_and_ps(_mm_cmpgt_ps(r, zero), _mm_castsi128_ps(_mm_cmpgt_epi32(cell, no_cell)));
    const int mask = _mm_movemask_ps(ok);
    if (mask == 0) continue;  // sky, or beyond the map: most of the upper rows
    if (mask == 0xF) {        // out of c, n <= c: the four fit
      _mm_storeu_si128(reinterpret_cast<__m128i*>(pixel + n), _mm_add_epi32(_mm_set1_epi32(first_pixel + c), lanes));
      _mm_storeu_ps(z + n, _mm_loadu_ps(z_row + c));
      _mm_storeu_ps(range + n, r);
      n += 4;
      continue;
    }
    for (int k = 0; k < 4; ++k) {
      if ((mask >> k & 1) != 0) take(c + k);
    }
  }
  for (; c < cols; ++c) {
    if (range_row[c] > 0.0f && cell_row[c] >= 0) take(c);
  }
  return n;
}

int find_jumps_sse2(const float* z, const float* range, int n, const JumpTest& test, int32_t* jump_at) noexcept {
  int count = 0, k = 1;
  const __m128 half = _mm_set1_ps(0.5f), zero = _mm_setzero_ps();
  const __m128 scale = _mm_set1_ps(test.noise_scale), height = _mm_set1_ps(test.sensor_height_m);
  const __m128 jump = _mm_set1_ps(test.jump_m);
  for (; k + 4 <= n - 1; k += 4) {  // returns k..k+3, their neighbours k-1..k+4 < n
    const __m128 zm = _mm_loadu_ps(z + k);
    const __m128 mid = _mm_mul_ps(half, _mm_add_ps(_mm_loadu_ps(z + k - 1), _mm_loadu_ps(z + k + 1)));
    const __m128 r = _mm_loadu_ps(range + k);
    // std::max(a, b) is (a < b ? b : a), which is _mm_max_ps(b, a) also for NaN.
    const __m128 noise = _mm_mul_ps(scale, _mm_max_ps(zero, _mm_sub_ps(height, zm)));
    const __m128 lhs = _mm_mul_ps(abs_ps(_mm_sub_ps(zm, mid)), r);
    const __m128 rhs = _mm_max_ps(noise, _mm_mul_ps(jump, r));
    auto mask = static_cast<unsigned>(_mm_movemask_ps(_mm_cmpgt_ps(lhs, rhs)));
    while (mask != 0) {
      jump_at[count++] = k + std::countr_zero(mask);
      mask &= mask - 1;
    }
  }
  for (; k < n - 1; ++k) {
    if (test.jumps(z[k - 1], z[k], z[k + 1], range[k])) jump_at[count++] = k;
  }
  return count;
}

void ring_links(const float* x, const float* y, const float* z, int n, const LinkLimits& limits, float* rho,
                float* along, uint8_t* linked) noexcept {
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m128 vx = _mm_loadu_ps(x + k), vy = _mm_loadu_ps(y + k);
    _mm_storeu_ps(rho + k, _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(vx, vx), _mm_mul_ps(vy, vy))));
  }
  for (; k < n; ++k) rho[k] = std::sqrt(x[k] * x[k] + y[k] * y[k]);
  const __m128 min_rho = _mm_set1_ps(0.1f);  // metres: the along-ring step of a return at the sensor stays finite
  const __m128 gap = _mm_set1_ps(limits.max_gap_m), radial = _mm_set1_ps(limits.max_radial_m);
  const __m128 step = _mm_set1_ps(limits.max_step_m);
  const auto link = [&](int i) noexcept {
    along[i] = std::abs(x[i - 1] * y[i] - y[i - 1] * x[i]) / std::max(rho[i], 0.1f);
    const bool ok = along[i] <= limits.max_gap_m && std::abs(rho[i] - rho[i - 1]) <= limits.max_radial_m &&
                    std::abs(z[i] - z[i - 1]) <= limits.max_step_m;
    linked[i] = ok ? 1 : 0;
  };
  k = 1;
  for (; k + 4 <= n; k += 4) {
    const __m128 bx = _mm_loadu_ps(x + k), by = _mm_loadu_ps(y + k), ax = _mm_loadu_ps(x + k - 1),
                 ay = _mm_loadu_ps(y + k - 1);
    const __m128 b_rho = _mm_loadu_ps(rho + k), a_rho = _mm_loadu_ps(rho + k - 1);
    const __m128 cross = abs_ps(_mm_sub_ps(_mm_mul_ps(ax, by), _mm_mul_ps(ay, bx)));
    const __m128 a = _mm_div_ps(cross, _mm_max_ps(min_rho, b_rho));
    _mm_storeu_ps(along + k, a);
    const __m128 dz = abs_ps(_mm_sub_ps(_mm_loadu_ps(z + k), _mm_loadu_ps(z + k - 1)));
    const __m128 ok = _mm_and_ps(_mm_and_ps(_mm_cmple_ps(a, gap), _mm_cmple_ps(abs_ps(_mm_sub_ps(b_rho, a_rho)), radial)),
                                 _mm_cmple_ps(dz, step));
    store_flags(ok, linked + k);
  }
  for (; k < n; ++k) link(k);
}

}  // namespace drivable::pipeline
