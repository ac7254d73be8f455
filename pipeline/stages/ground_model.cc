#include "pipeline/stages/ground_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(DRIVABLE_FRONT_AVX2)
#include <immintrin.h>
#endif

#include "pipeline/stages/back_pixel_runs.h"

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
  const auto finish = [&](std::size_t c) noexcept {
    if (low_count[c] == 0) return;
    const float value = g_from_height(g[c] / static_cast<float>(low_count[c]), h);
    g[c] = value > 0.0f ? value : 0.0f;
  };
  std::size_t c = 0;
#if defined(__SSE2__)
  // Most cells have no low point (g stays 0): skip them eight at a time.
  for (; c + 8 <= cells; c += 8) {
    const __m128i counts = _mm_loadu_si128(reinterpret_cast<const __m128i*>(low_count.data() + c));
    if (_mm_movemask_epi8(_mm_cmpeq_epi16(counts, _mm_setzero_si128())) == 0xFFFF) continue;
    for (std::size_t k = c; k < c + 8; ++k) finish(k);
  }
#endif
  for (; c < cells; ++c) finish(c);
}

std::size_t init_reference_touched(const PointsView& points, std::span<const int32_t> pixel_cell,
                                   std::span<const uint8_t> cell_state, std::span<const float> cell_min_z,
                                   const GroundModelParams& params, std::span<uint16_t> low_count, std::span<float> g,
                                   std::span<int32_t> touched, std::size_t previous) noexcept {
  for (std::size_t k = 0; k < std::min(previous, touched.size()); ++k) {
    const auto c = static_cast<std::size_t>(touched[k]);
    g[c] = 0.0f;
    low_count[c] = 0;
  }
  std::size_t count = 0;
  const std::size_t n = pixel_cell.size();
  constexpr auto kGroundCell = static_cast<uint8_t>(CellState::kGround);
  constexpr unsigned kCountLimit = std::numeric_limits<uint16_t>::max();
  // As in init_reference: g holds the sum of the low points (in point order, so the same rounding) until the finish.
  for (std::size_t i = 0; i < n;) {
    // Runs without a cell are skipped sixteen pixels at a time.
    i = next_mapped_pixel(pixel_cell.data(), i, n);
    // A range-map row meets a cell in runs of neighbouring pixels: the cell's class, minimum, sum and count are read
    // once per run and the sum continues in a register, adding the same values in the same order.
    while (i < n && pixel_cell[i] >= 0) {
      const int32_t cell = pixel_cell[i];
      const auto c = static_cast<std::size_t>(cell);
      if (cell_state[c] != kGroundCell) {
        while (++i < n && pixel_cell[i] == cell) {
        }
        continue;
      }
      const float min_z = cell_min_z[c];
      float sum = g[c];
      unsigned low = 0;
      do {
        const float z = points.z[i];
        if (z - min_z < params.low_band_m) {
          sum += z;
          ++low;
        }
      } while (++i < n && pixel_cell[i] == cell);
      if (low == 0) continue;
      if (low_count[c] == 0 && count < touched.size()) touched[count++] = cell;
      g[c] = sum;
      low_count[c] = static_cast<uint16_t>(std::min(kCountLimit, low_count[c] + low));
    }
  }
  const float h = params.height_limit_m;
  for (std::size_t k = 0; k < count; ++k) {
    const auto c = static_cast<std::size_t>(touched[k]);
    const float value = g_from_height(g[c] / static_cast<float>(low_count[c]), h);
    g[c] = value > 0.0f ? value : 0.0f;
  }
  return count;
}

namespace {

constexpr float kUnknownAsInf = std::numeric_limits<float>::infinity();

// Row pass of the dilation: out[c] = minimum of the positive values of in[c - 2 .. c + 2] (+inf when none).
// Separate restrict-qualified loops so that the compiler vectorises them.
void row_minimum5(const float* __restrict in, int cols, float* __restrict known, float* __restrict out) noexcept {
  constexpr float kInf = kUnknownAsInf;
  for (int c = 0; c < cols; ++c) known[c] = in[c] > 0.0f ? in[c] : kInf;
  const int inner_begin = std::min(2, cols), inner_end = std::max(inner_begin, cols - 2);
  for (int c = 0; c < inner_begin; ++c) {
    float m = kInf;
    for (int k = 0; k <= std::min(cols - 1, c + 2); ++k) m = std::min(m, known[k]);
    out[c] = m;
  }
  for (int k = inner_begin; k < inner_end; ++k) {
    out[k] = std::min(std::min(std::min(known[k - 2], known[k - 1]), std::min(known[k + 1], known[k + 2])), known[k]);
  }
  for (int c = inner_end; c < cols; ++c) {
    float m = kInf;
    for (int k = std::max(0, c - 2); k < cols; ++k) m = std::min(m, known[k]);
    out[c] = m;
  }
}

void copy_row(const float* __restrict in, int cols, float* __restrict out) noexcept {
  for (int c = 0; c < cols; ++c) out[c] = in[c];
}

void min_into(const float* __restrict in, int cols, float* __restrict out) noexcept {
  for (int c = 0; c < cols; ++c) out[c] = std::min(out[c], in[c]);
}

// Known cells keep their value; unknown ones take the window minimum, or stay 0 when the window has no value.
void fill_unknown(const float* __restrict in, int cols, float* __restrict out) noexcept {
  for (int c = 0; c < cols; ++c) out[c] = in[c] != 0.0f ? in[c] : (out[c] < kUnknownAsInf ? out[c] : 0.0f);
}

// The column pass and fill_unknown of a row with all five window rows inside the grid, in one loop.
void min5_fill(const float* __restrict a, const float* __restrict b, const float* __restrict c,
               const float* __restrict d, const float* __restrict e, const float* __restrict in, int cols,
               float* __restrict out) noexcept {
  for (int k = 0; k < cols; ++k) {
    const float m = std::min(std::min(std::min(a[k], b[k]), std::min(c[k], d[k])), e[k]);
    out[k] = in[k] != 0.0f ? in[k] : (m < kUnknownAsInf ? m : 0.0f);
  }
}

}  // namespace

namespace {

// The cells a windowed pass reads and writes: rows [r0, r1), columns [c0, c1) of a row-major grid `stride` cells
// wide. Values outside the window are 0 (unknown), which every pass here treats like cells outside the grid, so a
// pass over a window that holds every non-zero cell gives the whole-grid result inside it.
struct Window {
  int r0, r1, c0, c1;
  std::size_t stride;
  [[nodiscard]] int rows() const noexcept { return r1 - r0; }
  [[nodiscard]] int cols() const noexcept { return c1 - c0; }
  [[nodiscard]] std::size_t at(int r, int c) const noexcept {
    return static_cast<std::size_t>(r) * stride + static_cast<std::size_t>(c);
  }
};

Window window_of(const CellBox& box, const GridShape& grid) noexcept {
  return Window{box.row0, box.row1, box.col0, box.col1, static_cast<std::size_t>(grid.cols)};
}

void dilate_window(const float* src, const Window& w, float* scratch, float* dst) noexcept {
  constexpr int kRadius = 2;  // 5 x 5 window = the 24-neighbourhood
  constexpr int kRing = 2 * kRadius + 1;
  // The minimum over a square window is separable: first along each row, then along each column. The row minima
  // live in a ring of five rows at the start of `scratch` and row r of dst serves as the row of known values
  // before it is written, so every row is read once from src and written once to dst (min is exact in any
  // order). Zero (unknown) values do not take part, so they read as +inf.
  const int rows = w.rows(), cols = w.cols();
  if (rows <= 0 || cols <= 0) return;
  const auto ucols = static_cast<std::size_t>(cols);
  const auto in_row = [&](int r) noexcept { return src + w.at(w.r0 + r, w.c0); };
  const auto out_row = [&](int r) noexcept { return dst + w.at(w.r0 + r, w.c0); };
  const auto ring = [&](int r) noexcept { return scratch + static_cast<std::size_t>(r % kRing) * ucols; };
  const auto row_minimum = [&](int r) noexcept { row_minimum5(in_row(r), cols, out_row(r), ring(r)); };
  for (int r = 0; r < std::min(rows, kRadius); ++r) row_minimum(r);
  for (int r = 0; r < rows; ++r) {
    if (r + kRadius < rows) row_minimum(r + kRadius);
    const int lo = std::max(0, r - kRadius), hi = std::min(rows - 1, r + kRadius);
    float* out = out_row(r);
    const float* in = in_row(r);
    if (hi - lo + 1 == kRing) {
      min5_fill(ring(lo), ring(lo + 1), ring(lo + 2), ring(lo + 3), ring(lo + 4), in, cols, out);
      continue;
    }
    copy_row(ring(lo), cols, out);
    for (int k = lo + 1; k <= hi; ++k) min_into(ring(k), cols, out);
    fill_unknown(in, cols, out);
  }
}

}  // namespace

void dilate_unknown(std::span<const float> src, int rows, int cols, std::span<float> scratch,
                    std::span<float> dst) noexcept {
  dilate_window(src.data(), Window{0, rows, 0, cols, static_cast<std::size_t>(std::max(cols, 0))}, scratch.data(),
                dst.data());
}

CellBox dilate_unknown_box(std::span<const float> src, const GridShape& grid, const CellBox& box,
                           std::span<float> scratch, std::span<float> dst) noexcept {
  // A cell more than two cells from the box has only unknown cells in its 5 x 5 window: it stays 0.
  const CellBox out = box.grown(2, grid);
  if (!out.empty()) dilate_window(src.data(), window_of(out, grid), scratch.data(), dst.data());
  return out;
}

namespace {

// Eq. 7 for cell (r, c) of the window (grid coordinates): the new value, or the centre when the cell is not
// filtered. Neighbours outside the window are skipped (they are 0, which never takes part). `flat` are the eight
// neighbour offsets in the flat index (column then row, per offset), `offsets` the same in cells.
float extremum_cell(const float* src, const Window& w, int r, int c, bool interior, const std::array<int, 4>& offsets,
                    const std::array<std::ptrdiff_t, 8>& flat) noexcept {
  const std::size_t i = w.at(r, c);
  const float centre = src[i];
  if (centre <= 0.0f) return centre;
  std::array<float, 8> v{};
  int n = 0;
  if (interior) {
    // Every neighbour is inside the window: no bounds checks.
    const float* p = src + i;
    for (std::size_t k = 0; k < 8; ++k) {
      const float x = p[flat[k]];
      if (x > 0.0f) v[static_cast<std::size_t>(n++)] = x;
    }
  } else {
    for (int a : offsets) {
      const int cc = c + a;
      if (cc >= w.c0 && cc < w.c1) {
        const float x = src[w.at(r, cc)];
        if (x > 0.0f) v[static_cast<std::size_t>(n++)] = x;
      }
      const int rr = r + a;
      if (rr >= w.r0 && rr < w.r1) {
        const float x = src[w.at(rr, c)];
        if (x > 0.0f) v[static_cast<std::size_t>(n++)] = x;
      }
    }
  }
  if (n < 2) return centre;
  float lo = v[0], hi = v[0], sum = 0.0f;
  for (int k = 0; k < n; ++k) {
    lo = std::min(lo, v[static_cast<std::size_t>(k)]);
    hi = std::max(hi, v[static_cast<std::size_t>(k)]);
    sum += v[static_cast<std::size_t>(k)];
  }
  if (centre < hi && centre > lo) return centre;  // not a local extremum
  if (hi == lo) return lo;                        // equal weights of equal values: Eq. 7 gives that value
  const float ave = sum / static_cast<float>(n);
  float wsum = 0.0f, acc = 0.0f;
  for (int k = 0; k < n; ++k) {
    const float d = std::fabs(v[static_cast<std::size_t>(k)] - ave) + kXi;
    const float wk = 1.0f / (d * d);
    wsum += wk;
    acc += wk * v[static_cast<std::size_t>(k)];
  }
  return acc / wsum;
}

#if defined(__SSE2__)
// Interior columns [begin, end) of row r, four cells at a time: a branch-free screen finds the cells that are
// positive local extrema (ties included) with two or more positive neighbours, and only those take the exact
// one-cell path; every other cell is copied, as in extremum_cell.
void extremum_row_sse2(const float* src, const Window& w, int r, int begin, int end, const std::array<int, 4>& offsets,
                       const std::array<std::ptrdiff_t, 8>& flat, float* dst) noexcept {
  const __m128 zero = _mm_setzero_ps(), inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128i one_int = _mm_set1_epi32(1);  // n > 1: two or more positive neighbours
  int c = begin;
  for (; c + 4 <= end; c += 4) {
    const float* p = src + w.at(r, c);
    const __m128 centre = _mm_loadu_ps(p);
    _mm_storeu_ps(dst + w.at(r, c), centre);
    if (_mm_movemask_ps(_mm_cmpgt_ps(centre, zero)) == 0) continue;
    __m128 lo = inf, hi = zero;
    __m128i n = _mm_setzero_si128();
    for (std::size_t k = 0; k < 8; ++k) {
      const __m128 x = _mm_loadu_ps(p + flat[k]);
      const __m128 positive = _mm_cmpgt_ps(x, zero);
      n = _mm_sub_epi32(n, _mm_castps_si128(positive));  // mask -1 per positive neighbour
      lo = _mm_min_ps(lo, _mm_or_ps(_mm_and_ps(positive, x), _mm_andnot_ps(positive, inf)));
      hi = _mm_max_ps(hi, _mm_and_ps(positive, x));
    }
    const __m128 inside = _mm_and_ps(_mm_cmplt_ps(centre, hi), _mm_cmpgt_ps(centre, lo));
    const __m128 enough = _mm_castsi128_ps(_mm_cmpgt_epi32(n, one_int));
    const __m128 filtered = _mm_andnot_ps(inside, _mm_and_ps(enough, _mm_cmpgt_ps(centre, zero)));
    if (_mm_movemask_ps(filtered) == 0) continue;
    // All positive neighbours equal (common where the dilation copied one value): Eq. 7 gives that value.
    const __m128 flat_top = _mm_and_ps(filtered, _mm_cmpeq_ps(lo, hi));
    __m128 out = _mm_or_ps(_mm_and_ps(flat_top, lo), _mm_andnot_ps(flat_top, centre));
    const __m128 work = _mm_andnot_ps(flat_top, filtered);
    if (_mm_movemask_ps(work) != 0) {
      // Eq. 7 per lane with the operations of extremum_cell in the same order; a neighbour that is not positive
      // adds exactly 0 to every sum, so each lane equals the one-cell result bit for bit.
      __m128 sum = zero;
      for (std::size_t k = 0; k < 8; ++k) {
        const __m128 x = _mm_loadu_ps(p + flat[k]);
        sum = _mm_add_ps(sum, _mm_and_ps(_mm_cmpgt_ps(x, zero), x));
      }
      const __m128 ave = _mm_div_ps(sum, _mm_cvtepi32_ps(n));
      const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF));
      const __m128 xi = _mm_set1_ps(kXi), one = _mm_set1_ps(1.0f);
      __m128 wsum = zero, acc = zero;
      for (std::size_t k = 0; k < 8; ++k) {
        const __m128 x = _mm_loadu_ps(p + flat[k]);
        const __m128 d = _mm_add_ps(_mm_and_ps(_mm_sub_ps(x, ave), abs_mask), xi);
        const __m128 wk = _mm_and_ps(_mm_cmpgt_ps(x, zero), _mm_div_ps(one, _mm_mul_ps(d, d)));
        wsum = _mm_add_ps(wsum, wk);
        acc = _mm_add_ps(acc, _mm_mul_ps(wk, x));
      }
      // Lanes outside `work` may divide 0 by 0 here; their NaN is not selected.
      out = _mm_or_ps(_mm_and_ps(work, _mm_div_ps(acc, wsum)), _mm_andnot_ps(work, out));
    }
    _mm_storeu_ps(dst + w.at(r, c), out);
  }
  for (; c < end; ++c) dst[w.at(r, c)] = extremum_cell(src, w, r, c, true, offsets, flat);
}
#endif

#if defined(DRIVABLE_FRONT_AVX2)
// extremum_row_sse2's screen and Eq. 7 on eight cells per step (AVX2 where the processor has it): per lane the same
// operations in the same order (the compares are the ordered ones of SSE2's cmpgt / cmplt / cmpeq), so the same bits.
// Returns the first column it left to the caller (fewer than eight remain before `end`).
__attribute__((target("avx2"))) int extremum_row_avx2(const float* src, const Window& w, int r, int begin, int end,
                                                       const std::array<std::ptrdiff_t, 8>& flat, float* dst) noexcept {
  const __m256 zero = _mm256_setzero_ps(), inf = _mm256_set1_ps(std::numeric_limits<float>::infinity());
  const __m256i one_int = _mm256_set1_epi32(1);  // n > 1: two or more positive neighbours
  int c = begin;
  for (; c + 8 <= end; c += 8) {
    const float* p = src + w.at(r, c);
    const __m256 centre = _mm256_loadu_ps(p);
    _mm256_storeu_ps(dst + w.at(r, c), centre);
    const __m256 centre_positive = _mm256_cmp_ps(centre, zero, _CMP_GT_OQ);
    if (_mm256_movemask_ps(centre_positive) == 0) continue;
    __m256 lo = inf, hi = zero;
    __m256i n = _mm256_setzero_si256();
    for (std::size_t k = 0; k < 8; ++k) {
      const __m256 x = _mm256_loadu_ps(p + flat[k]);
      const __m256 positive = _mm256_cmp_ps(x, zero, _CMP_GT_OQ);
      n = _mm256_sub_epi32(n, _mm256_castps_si256(positive));  // mask -1 per positive neighbour
      lo = _mm256_min_ps(lo, _mm256_blendv_ps(inf, x, positive));
      hi = _mm256_max_ps(hi, _mm256_and_ps(positive, x));
    }
    const __m256 inside = _mm256_and_ps(_mm256_cmp_ps(centre, hi, _CMP_LT_OQ), _mm256_cmp_ps(centre, lo, _CMP_GT_OQ));
    const __m256 enough = _mm256_castsi256_ps(_mm256_cmpgt_epi32(n, one_int));
    const __m256 filtered = _mm256_andnot_ps(inside, _mm256_and_ps(enough, centre_positive));
    if (_mm256_movemask_ps(filtered) == 0) continue;
    // All positive neighbours equal: Eq. 7 gives that value.
    const __m256 flat_top = _mm256_and_ps(filtered, _mm256_cmp_ps(lo, hi, _CMP_EQ_OQ));
    __m256 out = _mm256_blendv_ps(centre, lo, flat_top);
    const __m256 work = _mm256_andnot_ps(flat_top, filtered);
    if (_mm256_movemask_ps(work) != 0) {
      // A neighbour that is not positive adds exactly 0 to every sum, as in the SSE2 and one-cell paths.
      __m256 sum = zero;
      for (std::size_t k = 0; k < 8; ++k) {
        const __m256 x = _mm256_loadu_ps(p + flat[k]);
        sum = _mm256_add_ps(sum, _mm256_and_ps(_mm256_cmp_ps(x, zero, _CMP_GT_OQ), x));
      }
      const __m256 ave = _mm256_div_ps(sum, _mm256_cvtepi32_ps(n));
      const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
      const __m256 xi = _mm256_set1_ps(kXi), one = _mm256_set1_ps(1.0f);
      __m256 wsum = zero, acc = zero;
      for (std::size_t k = 0; k < 8; ++k) {
        const __m256 x = _mm256_loadu_ps(p + flat[k]);
        const __m256 d = _mm256_add_ps(_mm256_and_ps(_mm256_sub_ps(x, ave), abs_mask), xi);
        const __m256 wk = _mm256_and_ps(_mm256_cmp_ps(x, zero, _CMP_GT_OQ), _mm256_div_ps(one, _mm256_mul_ps(d, d)));
        wsum = _mm256_add_ps(wsum, wk);
        acc = _mm256_add_ps(acc, _mm256_mul_ps(wk, x));
      }
      // Lanes outside `work` may divide 0 by 0 here; their NaN is not selected.
      out = _mm256_blendv_ps(out, _mm256_div_ps(acc, wsum), work);
    }
    _mm256_storeu_ps(dst + w.at(r, c), out);
  }
  return c;
}
#endif

// Eq. 7 for the cells of `out` (grid coordinates) of the grid `w`: neighbours are looked up within the whole grid,
// so only cells near the grid's edges take the bounds-checked path.
void extremum_window(const float* src, const Window& w, const CellBox& out, int offset_near, int offset_far,
                     float* dst, bool avx2) noexcept {
  static_cast<void>(avx2);  // only the x86-64 builds have the AVX2 kernel
  const std::array<int, 4> offsets{-offset_far, -offset_near, offset_near, offset_far};
  const int reach = std::max(std::abs(offset_near), std::abs(offset_far));
  const auto stride = static_cast<std::ptrdiff_t>(w.stride);
  // Neighbour offsets in the flat index, in the order of the general path (column then row, per offset).
  std::array<std::ptrdiff_t, 8> flat{};
  for (std::size_t k = 0; k < 4; ++k) {
    flat[2 * k] = offsets[k];
    flat[2 * k + 1] = offsets[k] * stride;
  }
  for (int r = out.row0; r < out.row1; ++r) {
    const bool inner_row = r - reach >= w.r0 && r + reach < w.r1;
    const int inner_begin = inner_row ? std::min(std::max(out.col0, w.c0 + reach), out.col1) : out.col1;
    const int inner_end = inner_row ? std::max(inner_begin, std::min(out.col1, w.c1 - reach)) : out.col1;
    for (int c = out.col0; c < inner_begin; ++c) dst[w.at(r, c)] = extremum_cell(src, w, r, c, false, offsets, flat);
#if defined(__SSE2__)
    int vector_end = inner_begin;
#if defined(DRIVABLE_FRONT_AVX2)
    if (avx2) vector_end = extremum_row_avx2(src, w, r, inner_begin, inner_end, flat, dst);
#endif
    extremum_row_sse2(src, w, r, vector_end, inner_end, offsets, flat, dst);
#else
    for (int c = inner_begin; c < inner_end; ++c) dst[w.at(r, c)] = extremum_cell(src, w, r, c, true, offsets, flat);
#endif
    for (int c = inner_end; c < out.col1; ++c) dst[w.at(r, c)] = extremum_cell(src, w, r, c, false, offsets, flat);
  }
}

}  // namespace

void extremum_filter(std::span<const float> src, int rows, int cols, int offset_near, int offset_far,
                     std::span<float> dst) noexcept {
  extremum_filter(src, rows, cols, offset_near, offset_far, dst, front_simd_best());
}

void extremum_filter(std::span<const float> src, int rows, int cols, int offset_near, int offset_far,
                     std::span<float> dst, FrontSimd simd) noexcept {
  extremum_window(src.data(), Window{0, rows, 0, cols, static_cast<std::size_t>(std::max(cols, 0))},
                  CellBox{0, rows, 0, cols}, offset_near, offset_far, dst.data(), simd == FrontSimd::kAvx2 && front_avx2_available());
}

void extremum_filter_box(std::span<const float> src, const GridShape& grid, const CellBox& box, int offset_near,
                         int offset_far, std::span<float> dst) noexcept {
  extremum_filter_box(src, grid, box, offset_near, offset_far, dst, front_simd_best());
}

void extremum_filter_box(std::span<const float> src, const GridShape& grid, const CellBox& box, int offset_near,
                         int offset_far, std::span<float> dst, FrontSimd simd) noexcept {
  if (!box.empty()) {
    extremum_window(src.data(), window_of(CellBox::whole(grid), grid), box, offset_near, offset_far, dst.data(),
                    simd == FrontSimd::kAvx2 && front_avx2_available());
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

void mark_obstacle_cells(std::span<const uint8_t> cell_state, std::span<const uint16_t> cell_ground_points,
                         std::span<const uint16_t> cell_obstacle_points, std::span<uint8_t> obstacle) noexcept {
  const std::size_t n = obstacle.size();
  constexpr auto kObstacleCell = static_cast<uint8_t>(CellState::kObstacle);
  std::size_t c = 0;
#if defined(__SSE2__)
  // Sixteen cells at a time. The counts are unsigned: flipping the sign bit makes the signed compare an unsigned one.
  const __m128i state_obstacle = _mm_set1_epi8(static_cast<char>(kObstacleCell));
  const __m128i sign = _mm_set1_epi16(static_cast<short>(0x8000)), one = _mm_set1_epi8(1);
  const auto more_obstacle = [&](std::size_t i) noexcept {
    const __m128i ground = _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(cell_ground_points.data() + i)), sign);
    const __m128i other = _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(cell_obstacle_points.data() + i)), sign);
    return _mm_cmpgt_epi16(other, ground);  // 0xFFFF per cell where obstacle points > ground points
  };
  for (; c + 16 <= n; c += 16) {
    const __m128i by_points = _mm_packs_epi16(more_obstacle(c), more_obstacle(c + 8));  // -1 / 0 per cell
    const __m128i by_state =
        _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(cell_state.data() + c)), state_obstacle);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(obstacle.data() + c), _mm_and_si128(_mm_or_si128(by_points, by_state), one));
  }
#endif
  for (; c < n; ++c) {
    obstacle[c] = (cell_state[c] == kObstacleCell || cell_obstacle_points[c] > cell_ground_points[c]) ? 1 : 0;
  }
}

namespace {

#if defined(DRIVABLE_FRONT_AVX2)
// Byte k of kSpreadBits[m] is bit k of m: eight lane masks to eight flag bytes.
constexpr std::array<uint64_t, 256> kSpreadBits = [] {
  std::array<uint64_t, 256> t{};
  for (unsigned m = 0; m < 256; ++m)
    for (unsigned k = 0; k < 8; ++k) t[m] |= static_cast<uint64_t>((m >> k) & 1u) << (8 * k);
  return t;
}();

// step_flags_row's vector loop eight cells per step (AVX2 where the processor has it): the same compares per lane
// (ordered greater-than, as SSE2's cmpgt and the scalar '>'). Writes the flags of columns [0, returned) and returns
// the first column it left (fewer than ten remain).
// The lanes where a and b are both positive and differ by more than `limit`, as bits.
__attribute__((target("avx2"))) inline unsigned step8(__m256 a_positive, __m256 a, __m256 b, __m256 limit) noexcept {
  const __m256 zero = _mm256_setzero_ps();
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
  const __m256 both = _mm256_and_ps(a_positive, _mm256_cmp_ps(b, zero, _CMP_GT_OQ));
  const __m256 step = _mm256_and_ps(both, _mm256_cmp_ps(_mm256_and_ps(_mm256_sub_ps(a, b), abs_mask), limit, _CMP_GT_OQ));
  return static_cast<unsigned>(_mm256_movemask_ps(step));
}

__attribute__((target("avx2"))) int step_flags_row_avx2(const float* __restrict row, const float* __restrict down1,
                                                         const float* __restrict down2, int cols, float limit1,
                                                         float limit2, uint8_t* __restrict flags) noexcept {
  const __m256 zero = _mm256_setzero_ps(), l1 = _mm256_set1_ps(limit1), l2 = _mm256_set1_ps(limit2);
  int c = 0;
  for (; c + 10 <= cols; c += 8) {
    const __m256 a = _mm256_loadu_ps(row + c);
    const __m256 a_positive = _mm256_cmp_ps(a, zero, _CMP_GT_OQ);
    uint64_t packed = 0;
    if (_mm256_movemask_ps(a_positive) != 0) {
      packed = kSpreadBits[step8(a_positive, a, _mm256_loadu_ps(row + c + 1), l1)] |
               kSpreadBits[step8(a_positive, a, _mm256_loadu_ps(row + c + 2), l2)] << 1;
      if (down1 != nullptr) packed |= kSpreadBits[step8(a_positive, a, _mm256_loadu_ps(down1 + c), l1)] << 2;
      if (down2 != nullptr) packed |= kSpreadBits[step8(a_positive, a, _mm256_loadu_ps(down2 + c), l2)] << 3;
    }
    std::memcpy(flags + c, &packed, sizeof packed);
  }
  return c;
}
#endif

// Step flags of one row (bits 0-3 = right 1, right 2, down 1, down 2 is a step, as in mark_steps), every column
// written. `down1` / `down2` are the rows below, or null past the last row.
void step_flags_row(const float* __restrict row, const float* __restrict down1, const float* __restrict down2, int cols,
                    float limit1, float limit2, uint8_t* __restrict flags, bool avx2) noexcept {
  const auto is_step = [](float a, float b, float limit) noexcept {
    return static_cast<unsigned>((a > 0.0f) & (b > 0.0f) & (std::fabs(a - b) > limit));
  };
  const auto one_cell = [&](int c) noexcept {
    const float a = row[c];
    unsigned f = 0;
    if (c + 1 < cols) f |= is_step(a, row[c + 1], limit1);
    if (c + 2 < cols) f |= is_step(a, row[c + 2], limit2) << 1;
    if (down1 != nullptr) f |= is_step(a, down1[c], limit1) << 2;
    if (down2 != nullptr) f |= is_step(a, down2[c], limit2) << 3;
    flags[c] = static_cast<uint8_t>(f);
  };
  int c = 0;
#if defined(DRIVABLE_FRONT_AVX2)
  if (avx2) c = step_flags_row_avx2(row, down1, down2, cols, limit1, limit2, flags);
#endif
  static_cast<void>(avx2);  // only the x86-64 builds have the AVX2 kernel
#if defined(__SSE2__)
  // Four cells at a time while the pair two to the right is inside the row. Every pair needs a > 0, so a block
  // without a positive cell has no flag (most of the grid).
  const __m128 zero = _mm_setzero_ps(), l1 = _mm_set1_ps(limit1), l2 = _mm_set1_ps(limit2);
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF));
  const auto step4 = [&](__m128 a_positive, __m128 a, __m128 b, __m128 limit) noexcept {
    const __m128 both = _mm_and_ps(a_positive, _mm_cmpgt_ps(b, zero));
    return _mm_castps_si128(_mm_and_ps(both, _mm_cmpgt_ps(_mm_and_ps(_mm_sub_ps(a, b), abs_mask), limit)));
  };
  const __m128i bit0 = _mm_set1_epi32(1), bit1 = _mm_set1_epi32(2), bit2 = _mm_set1_epi32(4), bit3 = _mm_set1_epi32(8);
  for (; c + 6 <= cols; c += 4) {
    const __m128 a = _mm_loadu_ps(row + c);
    const __m128 a_positive = _mm_cmpgt_ps(a, zero);
    int32_t packed = 0;
    if (_mm_movemask_ps(a_positive) != 0) {
      __m128i f = _mm_or_si128(_mm_and_si128(step4(a_positive, a, _mm_loadu_ps(row + c + 1), l1), bit0),
                               _mm_and_si128(step4(a_positive, a, _mm_loadu_ps(row + c + 2), l2), bit1));
      if (down1 != nullptr) f = _mm_or_si128(f, _mm_and_si128(step4(a_positive, a, _mm_loadu_ps(down1 + c), l1), bit2));
      if (down2 != nullptr) f = _mm_or_si128(f, _mm_and_si128(step4(a_positive, a, _mm_loadu_ps(down2 + c), l2), bit3));
      const __m128i words = _mm_packs_epi32(f, f);
      packed = _mm_cvtsi128_si32(_mm_packus_epi16(words, words));
    }
    std::memcpy(flags + c, &packed, sizeof packed);
  }
#endif
  for (; c < cols; ++c) one_cell(c);
}

}  // namespace

namespace {

// mark_steps over the window: flags, marks and the final 0 / 1 only inside it. A pair that leaves the window has a
// 0 end, which is never a step, so no mark lands outside.
int mark_steps_window(const float* g, const Window& w, const GroundModelParams& params, uint8_t* step,
                      bool avx2) noexcept {
  if (w.rows() <= 0 || w.cols() <= 0) return 0;
  // In grey levels: the threshold scales like the heights (Eq. 5).
  const float limit1 = params.max_step_m * 255.0f / params.height_limit_m;
  const float limit2 = params.max_step2_m * 255.0f / params.height_limit_m;
  // Two passes: a branch-free (vectorised) pass that flags, per cell, which of its four pairs (right 1, right 2,
  // down 1, down 2) is a step (bits 0-3), then the marking from the flagged cells only. Marks are bit 7, so a mark
  // written ahead of the scan does not hide the flags of the cell it lands on.
  const std::size_t row_stride = w.stride;
  for (int r = w.r0; r < w.r1; ++r) {
    const float* row = g + w.at(r, w.c0);
    step_flags_row(row, r + 1 < w.r1 ? row + row_stride : nullptr, r + 2 < w.r1 ? row + 2 * row_stride : nullptr,
                   w.cols(), limit1, limit2, step + w.at(r, w.c0), avx2);
  }
  const auto mark_from = [&](std::size_t a, std::size_t stride, int span, float limit) noexcept {
    const std::size_t b = a + stride * static_cast<std::size_t>(span);
    const float low = std::min(g[a], g[b]);
    for (int k = 0; k <= span; ++k) {
      const std::size_t i = a + stride * static_cast<std::size_t>(k);
      if (g[i] - low > 0.5f * limit) step[i] = static_cast<uint8_t>(step[i] | 0x80u);
    }
  };
  const auto mark_cell = [&](std::size_t j) noexcept {
    const unsigned f = step[j] & 0x0Fu;
    if (f == 0) return;
    if (f & 1u) mark_from(j, 1, 1, limit1);
    if (f & 2u) mark_from(j, 1, 2, limit2);
    if (f & 4u) mark_from(j, row_stride, 1, limit1);
    if (f & 8u) mark_from(j, row_stride, 2, limit2);
  };
  // The window's cells as contiguous segments: the whole window when it spans the grid's width, else one per row.
  const bool full_width = static_cast<std::size_t>(w.cols()) == row_stride;
  const int segments = full_width ? 1 : w.rows();
  const std::size_t length = full_width ? static_cast<std::size_t>(w.rows()) * row_stride : static_cast<std::size_t>(w.cols());
  const auto segment_begin = [&](int k) noexcept { return w.at(w.r0 + k, w.c0); };
  for (int k = 0; k < segments; ++k) {
    const std::size_t begin = segment_begin(k), end = begin + length;
    std::size_t i = begin;
#if defined(__SSE2__)
    // Most cells have no flag: skip them sixteen at a time. Marks set bit 7 only, so the flags read (bits 0-3) are
    // those of the flag pass.
    const __m128i flag_bits = _mm_set1_epi8(0x0F);
    for (; i + 16 <= end; i += 16) {
      const __m128i block = _mm_loadu_si128(reinterpret_cast<const __m128i*>(step + i));
      const int flagged = _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_and_si128(block, flag_bits), _mm_setzero_si128()));
      if (flagged == 0xFFFF) continue;
      for (std::size_t j = i; j < i + 16; ++j) mark_cell(j);
    }
#endif
    for (; i < end; ++i) mark_cell(i);
  }
  int n = 0;
  for (int k = 0; k < segments; ++k) {
    const std::size_t begin = segment_begin(k), end = begin + length;
    std::size_t i = begin;
#if defined(__SSE2__)
    // Bit 7 to 0 / 1, sixteen cells at a time; the sums of absolute differences to zero count the marks.
    const __m128i low_bit = _mm_set1_epi8(1);
    __m128i count = _mm_setzero_si128();
    for (; i + 16 <= end; i += 16) {
      auto* p = reinterpret_cast<__m128i*>(step + i);
      const __m128i s = _mm_and_si128(_mm_srli_epi16(_mm_loadu_si128(p), 7), low_bit);
      _mm_storeu_si128(p, s);
      count = _mm_add_epi64(count, _mm_sad_epu8(s, _mm_setzero_si128()));
    }
    n += _mm_cvtsi128_si32(count) + _mm_cvtsi128_si32(_mm_unpackhi_epi64(count, count));
#endif
    for (; i < end; ++i) {
      const auto s = static_cast<uint8_t>(step[i] >> 7);
      step[i] = s;
      n += s;
    }
  }
  return n;
}

}  // namespace

int mark_steps(std::span<const float> g, int rows, int cols, const GroundModelParams& params,
               std::span<uint8_t> step) noexcept {
  return mark_steps_window(g.data(), Window{0, rows, 0, cols, static_cast<std::size_t>(std::max(cols, 0))}, params,
                           step.data(), front_avx2_available());
}

int mark_steps_box(std::span<const float> g, const GridShape& grid, const CellBox& box, const GroundModelParams& params,
                   std::span<uint8_t> step) noexcept {
  return mark_steps_box(g, grid, box, params, step, front_simd_best());
}

int mark_steps_box(std::span<const float> g, const GridShape& grid, const CellBox& box, const GroundModelParams& params,
                   std::span<uint8_t> step, FrontSimd simd) noexcept {
  return box.empty() ? 0
                     : mark_steps_window(g.data(), window_of(box, grid), params, step.data(),
                                         simd == FrontSimd::kAvx2 && front_avx2_available());
}

CellBox box_of_cells(std::span<const int32_t> cells, const GridShape& grid) noexcept {
  if (cells.empty() || grid.cols <= 0) return CellBox{};
  int32_t first = cells[0], last = cells[0];
  int c0 = grid.cols, c1 = -1;
  // Rows from the smallest and largest index; columns need every cell (a division each, on a list of a few
  // thousand cells).
  for (const int32_t cell : cells) {
    first = std::min(first, cell);
    last = std::max(last, cell);
    const int c = cell % grid.cols;
    c0 = std::min(c0, c);
    c1 = std::max(c1, c);
  }
  return CellBox{first / grid.cols, last / grid.cols + 1, c0, c1 + 1};
}

void drop_steep_high_ground(const GridShape& grid, float height_limit_m, float max_grade, std::span<const int32_t> cells,
                            std::span<float> g) noexcept {
  for (const int32_t cell : cells) {
    const auto c = static_cast<std::size_t>(cell);
    if (!(g[c] > 255.0f)) continue;
    const int row = cell / grid.cols, col = cell % grid.cols;
    const float distance = std::hypot(grid.centre_x(row), grid.centre_y(col));
    if (height_from_g(g[c], height_limit_m) > max_grade * distance) g[c] = 0.0f;
  }
}

}  // namespace drivable::pipeline
