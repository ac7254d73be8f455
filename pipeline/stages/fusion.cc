#include "pipeline/stages/fusion.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::pipeline {

Posteriors Posteriors::uniform(double right) noexcept {
  Posteriors out;
  for (auto& classifier : out.p) {
    classifier[0] = {right, 1.0 - right};  // says drivable
    classifier[1] = {1.0 - right, right};  // says not drivable
  }
  return out;
}

PlanarMotion PlanarMotion::between(const EgoPose& previous, const EgoPose& current) noexcept {
  PlanarMotion m;
  if (!previous.valid || !current.valid) return m;
  const double dx = current.x - previous.x, dy = current.y - previous.y;
  const double c = std::cos(previous.yaw), s = std::sin(previous.yaw);
  m.x = c * dx + s * dy;
  m.y = -s * dx + c * dy;
  m.yaw = current.yaw - previous.yaw;
  return m;
}

namespace {

// Index of the first / last non-zero byte of a[0, n) | b[0, n), or -1; sixteen bytes per compare where SSE2 is
// there. Pass b = a for one buffer.
int first_set(const uint8_t* a, const uint8_t* b, int n) noexcept {
  int k = 0;
#if defined(__SSE2__)
  for (; k + 16 <= n; k += 16) {
    const __m128i v = _mm_or_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + k)),
                                   _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + k)));
    const int zero = _mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()));
    if (zero != 0xFFFF) return k + std::countr_zero(static_cast<unsigned>(~zero & 0xFFFF));
  }
#endif
  for (; k < n; ++k)
    if ((a[k] | b[k]) != 0) return k;
  return -1;
}
int last_set(const uint8_t* a, const uint8_t* b, int n) noexcept {
  int k = n;
#if defined(__SSE2__)
  for (; k >= 16; k -= 16) {
    const __m128i v = _mm_or_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a + k - 16)),
                                   _mm_loadu_si128(reinterpret_cast<const __m128i*>(b + k - 16)));
    const int zero = _mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()));
    if (zero != 0xFFFF) return k - 16 + 31 - std::countl_zero(static_cast<unsigned>(~zero & 0xFFFF));
  }
#endif
  for (--k; k >= 0; --k)
    if ((a[k] | b[k]) != 0) return k;
  return -1;
}

#if defined(__SSE2__)
// Row and column indices of a grid this large fit the signed 16-bit lanes of _mm_madd_epi16.
constexpr int kMaxVectorGrid = 32767;

// The per-row constants of move_previous's transform (cos, sin, translation, 1 / cell, cos x, sin x).
struct VectorRow {
  float c, s, tx, ty, inv, cx, sx;
};

// move_previous's cells (r, first .. last) four at a time, each lane with the operations of the one-cell path in its
// order (centre_y, the products and sums, floor by truncation corrected below zero); the source byte is read per
// lane. Returns the first column not done.
int move_row_sse2(std::span<const uint8_t> previous, const GridShape& grid, const VectorRow& k, int r, int first,
                  int last, std::span<uint8_t> moved) noexcept {
  const __m128 cell = _mm_set1_ps(grid.cell_m), half = _mm_set1_ps(0.5f);
  const __m128 c = _mm_set1_ps(k.c), s = _mm_set1_ps(k.s), tx = _mm_set1_ps(k.tx), ty = _mm_set1_ps(k.ty);
  const __m128 inv = _mm_set1_ps(k.inv), cx = _mm_set1_ps(k.cx), sx = _mm_set1_ps(k.sx);
  const __m128i vehicle_row = _mm_set1_epi32(grid.vehicle_row), vehicle_col = _mm_set1_epi32(grid.vehicle_col);
  const __m128i rows = _mm_set1_epi32(grid.rows), cols = _mm_set1_epi32(grid.cols), below = _mm_set1_epi32(-1);
  const __m128i row_stride = _mm_set1_epi32(grid.cols | (1 << 16));  // pr * cols + pc * 1 in one madd
  const __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  const auto floor_int = [](__m128 v) noexcept {
    const __m128i t = _mm_cvttps_epi32(v);
    return _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), v)));  // t - 1 where t > v
  };
  alignas(16) std::array<int32_t, 4> source{};
  alignas(16) std::array<int32_t, 4> inside{};
  uint8_t* out = moved.data() + static_cast<std::size_t>(grid.index(r, 0));
  int col = first;
  for (; col + 3 <= last; col += 4) {
    const __m128i cv = _mm_add_epi32(_mm_set1_epi32(col), lane);
    const __m128 y = _mm_mul_ps(_mm_add_ps(_mm_cvtepi32_ps(_mm_sub_epi32(cv, vehicle_col)), half), cell);
    const __m128 px = _mm_add_ps(_mm_sub_ps(cx, _mm_mul_ps(s, y)), tx);
    const __m128 py = _mm_add_ps(_mm_add_ps(sx, _mm_mul_ps(c, y)), ty);
    const __m128i pr = _mm_add_epi32(floor_int(_mm_mul_ps(px, inv)), vehicle_row);
    const __m128i pc = _mm_add_epi32(floor_int(_mm_mul_ps(py, inv)), vehicle_col);
    const __m128i ok = _mm_and_si128(_mm_and_si128(_mm_cmpgt_epi32(pr, below), _mm_cmpgt_epi32(rows, pr)),
                                     _mm_and_si128(_mm_cmpgt_epi32(pc, below), _mm_cmpgt_epi32(cols, pc)));
    // Inside the grid both fit 16 bits; outside the lane reads cell 0 and is masked.
    const __m128i packed = _mm_and_si128(_mm_or_si128(pr, _mm_slli_epi32(pc, 16)), ok);
    _mm_store_si128(reinterpret_cast<__m128i*>(source.data()), _mm_madd_epi16(packed, row_stride));
    _mm_store_si128(reinterpret_cast<__m128i*>(inside.data()), ok);
    for (std::size_t j = 0; j < 4; ++j) {
      out[col + static_cast<int>(j)] =
          static_cast<uint8_t>(previous[static_cast<std::size_t>(source[j])] & static_cast<uint8_t>(inside[j]));
    }
  }
  return col;
}
#endif

}  // namespace

CellBox set_cells_box(std::span<const uint8_t> a, std::span<const uint8_t> b, const GridShape& grid,
                      const CellBox& within) noexcept {
  CellBox out{grid.rows, -1, grid.cols, -1};
  if (within.empty()) return CellBox{};
  const int width = within.col1 - within.col0;
  for (int r = within.row0; r < within.row1; ++r) {
    const auto at = static_cast<std::size_t>(grid.index(r, within.col0));
    const uint8_t* row_a = a.data() + at;
    const uint8_t* row_b = b.empty() ? row_a : b.data() + at;
    const int first = first_set(row_a, row_b, width);
    if (first < 0) continue;
    const int last = last_set(row_a, row_b, width);
    out.row0 = std::min(out.row0, r), out.row1 = r + 1;
    out.col0 = std::min(out.col0, within.col0 + first), out.col1 = std::max(out.col1, within.col0 + last + 1);
  }
  return out.row1 < 0 ? CellBox{} : out;
}

CellBox move_previous_box(std::span<const uint8_t> previous, const GridShape& grid, const PlanarMotion& motion,
                          const CellBox& set, std::span<uint8_t> moved) noexcept {
  if (set.empty()) return CellBox{};
  if (motion.x == 0.0 && motion.y == 0.0 && motion.yaw == 0.0) {
    for (int r = set.row0; r < set.row1; ++r) {
      const auto at = static_cast<std::size_t>(grid.index(r, set.col0));
      std::copy_n(previous.data() + at, set.col1 - set.col0, moved.data() + at);
    }
    return set;
  }
  // Only target cells whose source can lie in `set` need the transform; the others are 0. Per row the column range
  // comes from the linear source coordinates, widened by two cells against rounding, and every cell in it is
  // computed exactly as the one-cell transform does.
  const int r0 = set.row0, r1 = set.row1 - 1, c0 = set.col0, c1 = set.col1 - 1;
  const auto c = static_cast<float>(std::cos(motion.yaw)), s = static_cast<float>(std::sin(motion.yaw));
  const auto tx = static_cast<float>(motion.x), ty = static_cast<float>(motion.y);
  const float inv = 1.0f / grid.cell_m;
  // floor() without a library call (the build has no SSE4.1 rounding): exact for the grid's magnitudes.
  const auto floor_int = [](float v) noexcept {
    const int t = static_cast<int>(v);
    return t - (static_cast<float>(t) > v ? 1 : 0);
  };
  // Source coordinates in cells, relative to the vehicle cell, of target (r, col): u = a_u + b_u * col (rows),
  // v = a_v + b_v * col (columns). The box in the same units: u in [r0 - vr, r1 - vr + 1), v in [c0 - vc, c1 - vc + 1).
  const double lo_u = r0 - grid.vehicle_row, hi_u = r1 - grid.vehicle_row + 1;
  const double lo_v = c0 - grid.vehicle_col, hi_v = c1 - grid.vehicle_col + 1;
  const double bu = -static_cast<double>(s), bv = static_cast<double>(c);  // per column, in cells
  const auto range = [](double a, double b, double lo, double hi, double& from, double& to) {
    if (b == 0.0) {
      if (a < lo || a >= hi) from = 1.0, to = 0.0;  // empty
      return;
    }
    double t0 = (lo - a) / b, t1 = (hi - a) / b;
    if (t0 > t1) std::swap(t0, t1);
    from = std::max(from, t0), to = std::min(to, t1);
  };
  // Columns [first, last] of row r that need the transform; false when none does.
  const auto row_range = [&](int r, int& first, int& last) noexcept {
    const float x = grid.centre_x(r);
    const float cx = c * x, sx = s * x;  // the same products the per-cell expressions start with
    // Continuous source position of column 0's centre, in cells.
    const double y0 = grid.centre_y(0);
    const double au = (static_cast<double>(cx) - static_cast<double>(s) * y0 + tx) * inv;
    const double av = (static_cast<double>(sx) + static_cast<double>(c) * y0 + ty) * inv;
    double from = 0.0, to = grid.cols - 1;
    range(au, bu, lo_u, hi_u, from, to);
    range(av, bv, lo_v, hi_v, from, to);
    if (from > to) return false;
    first = std::max(0, static_cast<int>(std::floor(from)) - 2);
    last = std::min(grid.cols - 1, static_cast<int>(std::ceil(to)) + 2);
    return true;
  };
  // First the box of the rows' ranges (no allocation: the ranges are computed again when the cells are written).
  CellBox box{grid.rows, -1, grid.cols, -1};
  for (int r = 0; r < grid.rows; ++r) {
    int first = 0, last = 0;
    if (!row_range(r, first, last)) continue;
    box.row0 = std::min(box.row0, r), box.row1 = r + 1;
    box.col0 = std::min(box.col0, first), box.col1 = std::max(box.col1, last + 1);
  }
  if (box.row1 < 0) return CellBox{};
#if defined(__SSE2__)
  const bool vector_rows = grid.rows <= kMaxVectorGrid && grid.cols <= kMaxVectorGrid;
#endif
  for (int r = box.row0; r < box.row1; ++r) {
    uint8_t* row_out = moved.data() + static_cast<std::size_t>(grid.index(r, 0));
    int first = 0, last = 0;
    // Cells of the box outside [first, last] are 0: written once, not filled first and then overwritten.
    if (!row_range(r, first, last)) {
      std::fill(row_out + box.col0, row_out + box.col1, uint8_t{0});
      continue;
    }
    std::fill(row_out + box.col0, row_out + first, uint8_t{0});
    std::fill(row_out + last + 1, row_out + box.col1, uint8_t{0});
    const float x = grid.centre_x(r);
    const float cx = c * x, sx = s * x;
    int col = first;
#if defined(__SSE2__)
    if (vector_rows) col = move_row_sse2(previous, grid, VectorRow{c, s, tx, ty, inv, cx, sx}, r, first, last, moved);
#endif
    for (; col <= last; ++col) {
      const float y = grid.centre_y(col);
      const float px = cx - s * y + tx, py = sx + c * y + ty;
      const int pr = floor_int(px * inv) + grid.vehicle_row;
      const int pc = floor_int(py * inv) + grid.vehicle_col;
      moved[static_cast<std::size_t>(grid.index(r, col))] =
          grid.contains(pr, pc) ? previous[static_cast<std::size_t>(grid.index(pr, pc))] : uint8_t{0};
    }
  }
  return box;
}

void move_previous(std::span<const uint8_t> previous, const GridShape& grid, const PlanarMotion& motion,
                   std::span<uint8_t> moved) noexcept {
  const CellBox whole = CellBox::whole(grid);
  const CellBox written = move_previous_box(previous, grid, motion, set_cells_box(previous, {}, grid, whole), moved);
  fill_box_except(moved, grid, whole, written, uint8_t{0});
}

namespace {

// Cells [first + k * stride, + length) for k in [0, count): the whole grid as one run, or the rows of a box.
struct Runs {
  std::size_t first = 0, length = 0, stride = 0, count = 0;
  static Runs of(const GridShape& grid, const CellBox& box) noexcept {
    if (box.empty()) return Runs{};
    return Runs{static_cast<std::size_t>(grid.index(box.row0, box.col0)), static_cast<std::size_t>(box.col1 - box.col0),
                static_cast<std::size_t>(grid.cols), static_cast<std::size_t>(box.row1 - box.row0)};
  }
};

// bayes_decide on the cells of `runs`.
void bayes_runs(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                const Posteriors& posteriors, double lambda, std::span<uint8_t> drivable, std::span<float> probability,
                const Runs& runs, FusionCounts& counts) noexcept {
  counts = FusionCounts{};
  // p1 and p2 depend only on the four binary inputs: tabulate the 16 combinations once.
  std::array<float, 16> p1_table{}, p2_table{};
  for (int code = 0; code < 16; ++code) {
    double p1 = 0.0, p2 = 0.0;
    for (int i = 0; i < kClassifiers; ++i) {
      const int j = ((code >> i) & 1) ? 0 : 1;
      const double w = i == 3 ? lambda : 1.0;
      p1 += w * posteriors.p[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][0];
      p2 += w * posteriors.p[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][1];
    }
    p1_table[static_cast<std::size_t>(code)] = static_cast<float>(p1);
    p2_table[static_cast<std::size_t>(code)] = static_cast<float>(p2);
  }
  // The decision and the probability also depend on the code only: tabulated too, with code 0 (outside M: no
  // classifier says drivable) giving 0 and 0. Per cell that leaves a branch-free code, two lookups and a count.
  std::array<uint8_t, 16> yes_table{};
  std::array<float, 16> probability_table{};
  for (std::size_t code = 1; code < 16; ++code) {
    const float p1 = p1_table[code], p2 = p2_table[code];
    yes_table[code] = p1 > p2 ? 1 : 0;
    probability_table[code] = p1 / (p1 + p2);
  }
  const uint8_t* __restrict a1 = m1.data();
  const uint8_t* __restrict a2 = m2.data();
  const uint8_t* __restrict a3 = m3.data();
  uint8_t* __restrict out = drivable.data();
  float* __restrict prob = probability.data();
  // Four histograms used in turn, so that runs of equal codes do not chain every count through one memory slot.
  std::array<std::array<int64_t, 16>, 4> seen{};
  const auto decide = [&](std::size_t c) noexcept {
    const unsigned a = a1[c] ? 1u : 0u, b = a2[c] ? 1u : 0u, d = a3[c] ? 1u : 0u;
    const std::size_t code = a | (b << 1) | (d << 2) | ((b & d) << 3);
    out[c] = yes_table[code];
    prob[c] = probability_table[code];
    ++seen[c & 3u][code];
  };
#if defined(__SSE2__)
  // The code depends on (M1, M2, M3) alone: k = m1 | m2 << 1 | m3 << 2 gives code k | (m2 & m3) << 3. Per sixteen
  // cells: byte masks of the eight combinations, the decision as their union over the k that say drivable, the
  // probability by table, and the histogram as byte counters (summed every 255 blocks, before they could wrap).
  std::array<uint8_t, 8> yes8{};
  std::array<float, 8> probability8{};
  std::array<int64_t, 8> seen8{};
  for (std::size_t k = 1; k < 8; ++k) {
    const std::size_t code = k | (((k >> 1) & (k >> 2) & 1u) << 3);
    yes8[k] = yes_table[code];
    probability8[k] = probability_table[code];
  }
  const __m128i zero = _mm_setzero_si128(), ones = _mm_set1_epi8(-1);
  const __m128i bit0 = _mm_set1_epi8(1), bit1 = _mm_set1_epi8(2), bit2 = _mm_set1_epi8(4);
  __m128i counter[8];  // std::array drops the vector type's attributes
  for (__m128i& k : counter) k = zero;
  int counted_blocks = 0;
  const auto flush = [&]() noexcept {
    for (std::size_t k = 1; k < 8; ++k) {
      const __m128i sums = _mm_sad_epu8(counter[k], zero);  // two 64-bit sums of eight bytes each
      seen8[k] += _mm_cvtsi128_si32(sums) + _mm_cvtsi128_si32(_mm_srli_si128(sums, 8));
      counter[k] = zero;
    }
    counted_blocks = 0;
  };
  alignas(16) std::array<uint8_t, 16> k_of{};
#endif
  for (std::size_t run = 0; run < runs.count; ++run) {
    const std::size_t begin = runs.first + run * runs.stride, end = begin + runs.length;
    std::size_t c = begin;
#if defined(__SSE2__)
    for (; c + 16 <= end; c += 16) {
      const __m128i not1 = _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a1 + c)), zero);
      const __m128i not2 = _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a2 + c)), zero);
      const __m128i not3 = _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(a3 + c)), zero);
      // Most of the grid is outside M = M1 | M2 | M3 in large areas: sixteen such cells at a time are two stores.
      if (_mm_movemask_epi8(_mm_and_si128(_mm_and_si128(not1, not2), not3)) == 0xFFFF) {
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c), zero);
        for (std::size_t k = 0; k < 16; k += 4) _mm_storeu_ps(prob + c + k, _mm_setzero_ps());
        continue;
      }
      const __m128i set1 = _mm_xor_si128(not1, ones), set2 = _mm_xor_si128(not2, ones);
      const __m128i set3 = _mm_xor_si128(not3, ones);
      const __m128i low[4] = {_mm_and_si128(not1, not2), _mm_and_si128(set1, not2),
                              _mm_and_si128(not1, set2), _mm_and_si128(set1, set2)};
      __m128i yes = zero;
      for (std::size_t k = 1; k < 8; ++k) {
        const __m128i in_k = _mm_and_si128(low[k & 3u], (k & 4u) != 0 ? set3 : not3);
        counter[k] = _mm_sub_epi8(counter[k], in_k);
        if (yes8[k] != 0) yes = _mm_or_si128(yes, in_k);
      }
      _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c), _mm_and_si128(yes, bit0));
      const __m128i k_bytes = _mm_or_si128(_mm_or_si128(_mm_and_si128(set1, bit0), _mm_and_si128(set2, bit1)),
                                           _mm_and_si128(set3, bit2));
      _mm_store_si128(reinterpret_cast<__m128i*>(k_of.data()), k_bytes);
      for (std::size_t j = 0; j < 16; ++j) prob[c + j] = probability8[k_of[j]];
      if (++counted_blocks == 255) flush();
    }
#endif
    for (; c < end; ++c) decide(c);
  }
#if defined(__SSE2__)
  flush();
  for (std::size_t k = 1; k < 8; ++k) seen[0][k | (((k >> 1) & (k >> 2) & 1u) << 3)] += seen8[k];
#endif
  std::array<int64_t, 16> decided{}, undecided{};
  // Code 0 is outside M: not counted.
  for (std::size_t code = 1; code < 16; ++code) {
    const int64_t cells = seen[0][code] + seen[1][code] + seen[2][code] + seen[3][code];
    (yes_table[code] ? decided : undecided)[code] = cells;
  }
  for (std::size_t code = 0; code < 16; ++code) {
    counts.candidates += decided[code] + undecided[code];
    counts.drivable += decided[code];
    for (int i = 0; i < kClassifiers; ++i) {
      const std::size_t j = ((code >> i) & 1u) ? 0 : 1;
      counts.in_drivable[static_cast<std::size_t>(i)][j] += decided[code];
      counts.in_other[static_cast<std::size_t>(i)][j] += undecided[code];
    }
  }
}

}  // namespace

void bayes_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                  const Posteriors& posteriors, double lambda, std::span<uint8_t> drivable,
                  std::span<float> probability, FusionCounts& counts) noexcept {
  bayes_runs(m1, m2, m3, posteriors, lambda, drivable, probability, Runs{0, drivable.size(), 0, 1}, counts);
}

void bayes_decide_box(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                      const GridShape& grid, const CellBox& box, const Posteriors& posteriors, double lambda,
                      std::span<uint8_t> drivable, std::span<float> probability, FusionCounts& counts) noexcept {
  bayes_runs(m1, m2, m3, posteriors, lambda, drivable, probability, Runs::of(grid, box), counts);
}

Posteriors estimate_posteriors(const FusionCounts& counts, double min_p, double max_p) noexcept {
  Posteriors out;
  // Eq. 26; the +1 of the paper's second denominator is applied to both so an empty A_d divides safely.
  const double drivable = static_cast<double>(counts.drivable) + 1.0;
  const double other = static_cast<double>(counts.candidates - counts.drivable) + 1.0;
  for (std::size_t i = 0; i < kClassifiers; ++i) {
    for (std::size_t j = 0; j < 2; ++j) {
      const double t1 = static_cast<double>(counts.in_drivable[i][j]) / drivable;
      const double t2 = static_cast<double>(counts.in_other[i][j]) / other;
      const double sum = t1 + t2;
      // Eqs. 27-29; with no evidence at all the classifier says nothing (0.5).
      const double q1 = sum > 0.0 ? t1 / sum : 0.5;
      const double q2 = sum > 0.0 ? t2 / sum : 0.5;
      out.p[i][j] = {std::clamp(q1, min_p, max_p), std::clamp(q2, min_p, max_p)};
    }
  }
  return out;
}

Posteriors mean_posteriors(std::span<const Posteriors> history) noexcept {
  Posteriors out;
  if (history.empty()) return out;
  for (const Posteriors& h : history) {
    for (std::size_t i = 0; i < kClassifiers; ++i) {
      for (std::size_t j = 0; j < 2; ++j) {
        for (std::size_t k = 0; k < 2; ++k) out.p[i][j][k] += h.p[i][j][k];
      }
    }
  }
  const double scale = 1.0 / static_cast<double>(history.size());
  for (auto& classifier : out.p) {
    for (auto& given : classifier) {
      for (double& v : given) v *= scale;
    }
  }
  return out;
}

namespace {

void vote_cells(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3, int v_th,
                std::size_t begin, std::size_t end, std::span<uint8_t> drivable,
                std::span<float> probability) noexcept {
  for (std::size_t c = begin; c < end; ++c) {
    const int votes = (m1[c] ? 1 : 0) + (m2[c] ? 1 : 0) + (m3[c] ? 1 : 0);
    drivable[c] = votes >= v_th ? 1 : 0;
    probability[c] = static_cast<float>(votes) / 3.0f;
  }
}

}  // namespace

void vote_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3, int v_th,
                 std::span<uint8_t> drivable, std::span<float> probability) noexcept {
  vote_cells(m1, m2, m3, v_th, 0, drivable.size(), drivable, probability);
}

void vote_decide_box(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                     const GridShape& grid, const CellBox& box, int v_th, std::span<uint8_t> drivable,
                     std::span<float> probability) noexcept {
  if (box.empty()) return;
  for (int r = box.row0; r < box.row1; ++r) {
    const auto begin = static_cast<std::size_t>(grid.index(r, box.col0));
    vote_cells(m1, m2, m3, v_th, begin, begin + static_cast<std::size_t>(box.col1 - box.col0), drivable, probability);
  }
}

}  // namespace drivable::pipeline
