#include "pipeline/stages/elevation_map.h"

#include <algorithm>
#include <array>
#include <bit>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(DRIVABLE_FRONT_AVX2)
#include <immintrin.h>
#endif

namespace drivable::pipeline {

namespace {

#if defined(__SSE2__)
// GridShape::cell_of for four points, or -1 where a point has no return (range_m > 0 fails). The quotients are the
// scalar ones (IEEE division); floor is truncation corrected by one below zero, exact for |q| < 2^30, and points
// beyond that are outside any grid (as in the scalar path).
__m128i cells_of4(const GridShape& grid, __m128 x, __m128 y, __m128 range, __m128i* row_out = nullptr,
                  __m128i* col_out = nullptr, __m128i* keep_out = nullptr) noexcept {
  const __m128 cell_m = _mm_set1_ps(grid.cell_m), limit = _mm_set1_ps(1073741824.0f);
  const __m128 abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7FFFFFFF));
  const auto floor_of = [&](__m128 q, __m128& in_range) noexcept {
    const __m128i t = _mm_cvttps_epi32(q);
    in_range = _mm_and_ps(in_range, _mm_cmplt_ps(_mm_and_ps(q, abs_mask), limit));  // false for NaN too
    return _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), q)));  // -1 where t > q
  };
  __m128 ok = _mm_cmpgt_ps(range, _mm_setzero_ps());
  const __m128i r = _mm_add_epi32(floor_of(_mm_div_ps(x, cell_m), ok), _mm_set1_epi32(grid.vehicle_row));
  const __m128i c = _mm_add_epi32(floor_of(_mm_div_ps(y, cell_m), ok), _mm_set1_epi32(grid.vehicle_col));
  const __m128i minus_one = _mm_set1_epi32(-1);
  const __m128i inside = _mm_and_si128(
      _mm_and_si128(_mm_cmpgt_epi32(r, minus_one), _mm_cmplt_epi32(r, _mm_set1_epi32(grid.rows))),
      _mm_and_si128(_mm_cmpgt_epi32(c, minus_one), _mm_cmplt_epi32(c, _mm_set1_epi32(grid.cols))));
  // r * cols in 32 bits (SSE2 has no 32-bit multiply-low): even and odd lanes through the 64-bit products.
  const __m128i cols = _mm_set1_epi32(grid.cols);
  const __m128i even = _mm_mul_epu32(r, cols), odd = _mm_mul_epu32(_mm_srli_epi64(r, 32), cols);
  const __m128i row_start = _mm_unpacklo_epi32(_mm_shuffle_epi32(even, _MM_SHUFFLE(0, 0, 2, 0)),
                                               _mm_shuffle_epi32(odd, _MM_SHUFFLE(0, 0, 2, 0)));
  const __m128i index = _mm_add_epi32(row_start, c);
  const __m128i keep = _mm_and_si128(inside, _mm_castps_si128(ok));
  if (row_out != nullptr) *row_out = r;
  if (col_out != nullptr) *col_out = c;
  if (keep_out != nullptr) *keep_out = keep;
  return _mm_or_si128(_mm_and_si128(keep, index), _mm_andnot_si128(keep, minus_one));
}

// Lane-wise minimum / maximum of 32-bit integers (SSE2 has no pminsd / pmaxsd).
__m128i min_epi32(__m128i a, __m128i b) noexcept {
  const __m128i a_greater = _mm_cmpgt_epi32(a, b);
  return _mm_or_si128(_mm_and_si128(a_greater, b), _mm_andnot_si128(a_greater, a));
}
__m128i max_epi32(__m128i a, __m128i b) noexcept {
  const __m128i a_greater = _mm_cmpgt_epi32(a, b);
  return _mm_or_si128(_mm_and_si128(a_greater, a), _mm_andnot_si128(a_greater, b));
}
int horizontal_min(__m128i v) noexcept {
  v = min_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(1, 0, 3, 2)));
  return _mm_cvtsi128_si32(min_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(2, 3, 0, 1))));
}
int horizontal_max(__m128i v) noexcept {
  v = max_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(1, 0, 3, 2)));
  return _mm_cvtsi128_si32(max_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(2, 3, 0, 1))));
}
#endif

// One point into its cell's min / max / count (the scatter of Eq. 2).
inline void add_point(const CellStats& stats, std::size_t c, float z) noexcept {
  stats.min_z[c] = std::min(stats.min_z[c], z);
  stats.max_z[c] = std::max(stats.max_z[c], z);
  if (stats.points[c] != std::numeric_limits<uint16_t>::max()) ++stats.points[c];
}

// The scatter of Eq. 2 of the pixels [begin, size) whose cell is known. Returns the points inside.
int scatter_points(const PointsView& points, std::span<const int32_t> pixel_cell, const CellStats& stats,
                   std::size_t begin = 0) noexcept {
  int inside = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t k = begin; k < n; ++k) {
    const int cell = pixel_cell[k];
    if (cell < 0) continue;
    add_point(stats, static_cast<std::size_t>(cell), points.z[k]);
    ++inside;
  }
  return inside;
}

// Row and column ranges of cells, inclusive; empty while row1 < row0.
struct CellRange {
  int row0 = std::numeric_limits<int>::max(), row1 = std::numeric_limits<int>::min();
  int col0 = std::numeric_limits<int>::max(), col1 = std::numeric_limits<int>::min();
};

#if defined(DRIVABLE_FRONT_AVX2)
__attribute__((target("avx2"))) inline __m256i floor8(__m256 q, __m256& in_range) noexcept {
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7FFFFFFF));
  const __m256i t = _mm256_cvttps_epi32(q);
  in_range = _mm256_and_ps(in_range, _mm256_cmp_ps(_mm256_and_ps(q, abs_mask), _mm256_set1_ps(1073741824.0f),
                                                   _CMP_LT_OQ));  // false for NaN too
  return _mm256_add_epi32(t, _mm256_castps_si256(_mm256_cmp_ps(_mm256_cvtepi32_ps(t), q, _CMP_GT_OQ)));
}

// project_points_box's cells, ranges and scatter of the points [0, end) eight at a time (cells_of4's operations per
// lane), the scatter in index order right behind the cells. Returns the points inside; `range` takes the cells hit.
__attribute__((target("avx2"))) int project_avx2(const PointsView& points, const GridShape& grid,
                                                 std::span<int32_t> pixel_cell, const CellStats& stats,
                                                 std::size_t end, CellRange& range) noexcept {
  const __m256 cell_m = _mm256_set1_ps(grid.cell_m), zero = _mm256_setzero_ps();
  const __m256i minus_one = _mm256_set1_epi32(-1), rows = _mm256_set1_epi32(grid.rows);
  const __m256i cols = _mm256_set1_epi32(grid.cols);
  const __m256i vehicle_row = _mm256_set1_epi32(grid.vehicle_row), vehicle_col = _mm256_set1_epi32(grid.vehicle_col);
  const __m256i high = _mm256_set1_epi32(std::numeric_limits<int>::max());
  const __m256i low = _mm256_set1_epi32(std::numeric_limits<int>::min());
  __m256i rmin = high, rmax = low, cmin = high, cmax = low;
  int inside = 0;
  for (std::size_t i = 0; i + 8 <= end; i += 8) {
    __m256 ok = _mm256_cmp_ps(_mm256_loadu_ps(points.range_m.data() + i), zero, _CMP_GT_OQ);
    const __m256i r =
        _mm256_add_epi32(floor8(_mm256_div_ps(_mm256_loadu_ps(points.x.data() + i), cell_m), ok), vehicle_row);
    const __m256i c =
        _mm256_add_epi32(floor8(_mm256_div_ps(_mm256_loadu_ps(points.y.data() + i), cell_m), ok), vehicle_col);
    const __m256i in_grid =
        _mm256_and_si256(_mm256_and_si256(_mm256_cmpgt_epi32(r, minus_one), _mm256_cmpgt_epi32(rows, r)),
                         _mm256_and_si256(_mm256_cmpgt_epi32(c, minus_one), _mm256_cmpgt_epi32(cols, c)));
    const __m256i keep = _mm256_and_si256(in_grid, _mm256_castps_si256(ok));
    const __m256i index = _mm256_add_epi32(_mm256_mullo_epi32(r, cols), c);
    const __m256i cells = _mm256_blendv_epi8(minus_one, index, keep);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(pixel_cell.data() + i), cells);
    auto kept = static_cast<unsigned>(_mm256_movemask_ps(_mm256_castsi256_ps(keep)));
    if (kept == 0) continue;
    rmin = _mm256_min_epi32(rmin, _mm256_blendv_epi8(high, r, keep));
    rmax = _mm256_max_epi32(rmax, _mm256_blendv_epi8(low, r, keep));
    cmin = _mm256_min_epi32(cmin, _mm256_blendv_epi8(high, c, keep));
    cmax = _mm256_max_epi32(cmax, _mm256_blendv_epi8(low, c, keep));
    inside += std::popcount(kept);
    for (; kept != 0; kept &= kept - 1) {
      const auto k = i + static_cast<std::size_t>(std::countr_zero(kept));
      add_point(stats, static_cast<std::size_t>(pixel_cell[k]), points.z[k]);
    }
  }
  alignas(32) std::array<int32_t, 8> v;
  const auto reduce = [&v](int& out, bool lowest) noexcept {
    for (int32_t e : v) out = lowest ? std::min(out, e) : std::max(out, e);
  };
  _mm256_store_si256(reinterpret_cast<__m256i*>(v.data()), rmin);
  reduce(range.row0, true);
  _mm256_store_si256(reinterpret_cast<__m256i*>(v.data()), rmax);
  reduce(range.row1, false);
  _mm256_store_si256(reinterpret_cast<__m256i*>(v.data()), cmin);
  reduce(range.col0, true);
  _mm256_store_si256(reinterpret_cast<__m256i*>(v.data()), cmax);
  reduce(range.col1, false);
  return inside;
}
#endif

// classify_cells over cells [begin, end).
void classify_range(const CellStats& stats, float obstacle_spread_m, std::size_t begin, std::size_t end,
                    uint8_t* cell_state) noexcept {
  std::size_t c = begin;
#if defined(__SSE2__)
  // Eight cells at a time (the scalar rule below, as masks): ground = 1 where there are points, + 1 where the
  // spread also exceeds the limit. Empty cells have max - min = -inf, which never exceeds it.
  const __m128 spread = _mm_set1_ps(obstacle_spread_m);
  const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi32(1);
  for (; c + 8 <= end; c += 8) {
    const __m128i counts = _mm_loadu_si128(reinterpret_cast<const __m128i*>(stats.points.data() + c));
    const auto state_of = [&](std::size_t half) noexcept {
      const std::size_t i = c + 4 * half;
      const __m128i wide_counts = half == 0 ? _mm_unpacklo_epi16(counts, zero) : _mm_unpackhi_epi16(counts, zero);
      const __m128i ground = _mm_and_si128(_mm_cmpgt_epi32(wide_counts, zero), one);
      const __m128 wide = _mm_cmpgt_ps(_mm_sub_ps(_mm_loadu_ps(stats.max_z.data() + i), _mm_loadu_ps(stats.min_z.data() + i)), spread);
      return _mm_add_epi32(ground, _mm_and_si128(ground, _mm_castps_si128(wide)));
    };
    const __m128i bytes = _mm_packus_epi16(_mm_packs_epi32(state_of(0), state_of(1)), zero);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(cell_state + c), bytes);
  }
#endif
  for (; c < end; ++c) {
    CellState s = CellState::kUnknown;
    if (stats.points[c] > 0) {
      s = (stats.max_z[c] - stats.min_z[c] > obstacle_spread_m) ? CellState::kObstacle : CellState::kGround;
    }
    cell_state[c] = static_cast<uint8_t>(s);
  }
}

// Sets the cells of `box` to `value` row by row.
template <typename T>
void fill_cells(std::span<T> v, const GridShape& grid, const CellBox& box, T value) noexcept {
  if (box.empty()) return;
  for (int r = box.row0; r < box.row1; ++r) {
    const auto begin = v.begin() + grid.index(r, box.col0);
    std::fill(begin, begin + (box.col1 - box.col0), value);
  }
}

}  // namespace

int project_points(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                   const CellStats& stats) noexcept {
  std::fill(stats.min_z.begin(), stats.min_z.end(), std::numeric_limits<float>::infinity());
  std::fill(stats.max_z.begin(), stats.max_z.end(), -std::numeric_limits<float>::infinity());
  std::fill(stats.points.begin(), stats.points.end(), uint16_t{0});
  const std::size_t n = points.size();
  // First the cell of every pixel (sequential, four at a time), then the scatter into the cells: the scatter loop
  // is then short, so more of its cache misses overlap.
  std::size_t i = 0;
#if defined(__SSE2__)
  for (; i + 4 <= n; i += 4) {
    const __m128i cells = cells_of4(grid, _mm_loadu_ps(points.x.data() + i), _mm_loadu_ps(points.y.data() + i),
                                    _mm_loadu_ps(points.range_m.data() + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(pixel_cell.data() + i), cells);
  }
#endif
  for (; i < n; ++i) pixel_cell[i] = points.range_m[i] > 0.0f ? grid.cell_of(points.x[i], points.y[i]) : -1;
  return scatter_points(points, pixel_cell, stats);
}

int project_points_box(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                       const CellStats& stats, const CellBox& clear, CellBox& occupied) noexcept {
  return project_points_box(points, grid, pixel_cell, stats, clear, occupied, front_simd_best());
}

int project_points_box(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                       const CellStats& stats, const CellBox& clear, CellBox& occupied, FrontSimd simd) noexcept {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  fill_cells(stats.min_z, grid, clear, kInf);
  fill_cells(stats.max_z, grid, clear, -kInf);
  fill_cells(stats.points, grid, clear, uint16_t{0});
  const std::size_t n = points.size();
  // The cells as in project_points, with the row and column ranges of the cells hit on the way.
  CellRange range;
  int inside = 0;
  std::size_t i = 0;
#if defined(DRIVABLE_FRONT_AVX2)
  if (simd == FrontSimd::kAvx2 && front_avx2_available()) {
    i = n - n % 8;
    inside = project_avx2(points, grid, pixel_cell, stats, i, range);
  }
#else
  (void)simd;
#endif
  const std::size_t scattered = i;  // points [0, scattered) are in the stats already
  int& r0 = range.row0;
  int& r1 = range.row1;
  int& c0 = range.col0;
  int& c1 = range.col1;
#if defined(__SSE2__)
  const __m128i high = _mm_set1_epi32(std::numeric_limits<int>::max());
  const __m128i low = _mm_set1_epi32(std::numeric_limits<int>::min());
  __m128i rmin = high, rmax = low, cmin = high, cmax = low;
  for (; i + 4 <= n; i += 4) {
    __m128i r, c, keep;
    const __m128i cells = cells_of4(grid, _mm_loadu_ps(points.x.data() + i), _mm_loadu_ps(points.y.data() + i),
                                    _mm_loadu_ps(points.range_m.data() + i), &r, &c, &keep);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(pixel_cell.data() + i), cells);
    rmin = min_epi32(rmin, _mm_or_si128(_mm_and_si128(keep, r), _mm_andnot_si128(keep, high)));
    rmax = max_epi32(rmax, _mm_or_si128(_mm_and_si128(keep, r), _mm_andnot_si128(keep, low)));
    cmin = min_epi32(cmin, _mm_or_si128(_mm_and_si128(keep, c), _mm_andnot_si128(keep, high)));
    cmax = max_epi32(cmax, _mm_or_si128(_mm_and_si128(keep, c), _mm_andnot_si128(keep, low)));
  }
  r0 = std::min(r0, horizontal_min(rmin)), r1 = std::max(r1, horizontal_max(rmax));
  c0 = std::min(c0, horizontal_min(cmin)), c1 = std::max(c1, horizontal_max(cmax));
#endif
  for (; i < n; ++i) {
    const int cell = points.range_m[i] > 0.0f ? grid.cell_of(points.x[i], points.y[i]) : -1;
    pixel_cell[i] = cell;
    if (cell < 0) continue;
    const int r = cell / grid.cols, c = cell - r * grid.cols;
    r0 = std::min(r0, r), r1 = std::max(r1, r), c0 = std::min(c0, c), c1 = std::max(c1, c);
  }
  occupied = r1 < r0 ? CellBox{} : CellBox{r0, r1 + 1, c0, c1 + 1};
  return inside + scatter_points(points, pixel_cell, stats, scattered);
}

void classify_cells(const CellStats& stats, float obstacle_spread_m, std::span<uint8_t> cell_state) noexcept {
  classify_range(stats, obstacle_spread_m, 0, cell_state.size(), cell_state.data());
}

void classify_cells_box(const CellStats& stats, float obstacle_spread_m, const GridShape& grid, const CellBox& box,
                        const CellBox& previous, std::span<uint8_t> cell_state) noexcept {
  fill_box_except(cell_state, grid, previous, box, static_cast<uint8_t>(CellState::kUnknown));
  if (box.empty()) return;
  for (int r = box.row0; r < box.row1; ++r) {
    const auto begin = static_cast<std::size_t>(grid.index(r, box.col0));
    classify_range(stats, obstacle_spread_m, begin, begin + static_cast<std::size_t>(box.col1 - box.col0),
                   cell_state.data());
  }
}

}  // namespace drivable::pipeline
