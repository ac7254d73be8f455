#include "pipeline/stages/elevation_map.h"

#include <algorithm>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::pipeline {

int project_points(const PointsView& points, const GridShape& grid, std::span<int32_t> pixel_cell,
                   const CellStats& stats) noexcept {
  std::fill(stats.min_z.begin(), stats.min_z.end(), std::numeric_limits<float>::infinity());
  std::fill(stats.max_z.begin(), stats.max_z.end(), -std::numeric_limits<float>::infinity());
  std::fill(stats.points.begin(), stats.points.end(), uint16_t{0});
  int inside = 0;
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (!(points.range_m[i] > 0.0f)) {
      pixel_cell[i] = -1;
      continue;
    }
    const int cell = grid.cell_of(points.x[i], points.y[i]);
    pixel_cell[i] = cell;
    if (cell < 0) continue;
    const auto c = static_cast<std::size_t>(cell);
    const float z = points.z[i];
    stats.min_z[c] = std::min(stats.min_z[c], z);
    stats.max_z[c] = std::max(stats.max_z[c], z);
    if (stats.points[c] != std::numeric_limits<uint16_t>::max()) ++stats.points[c];
    ++inside;
  }
  return inside;
}

void classify_cells(const CellStats& stats, float obstacle_spread_m, std::span<uint8_t> cell_state) noexcept {
  const std::size_t n = cell_state.size();
  std::size_t c = 0;
#if defined(__SSE2__)
  // Eight cells at a time (the scalar rule below, as masks): ground = 1 where there are points, + 1 where the
  // spread also exceeds the limit. Empty cells have max - min = -inf, which never exceeds it.
  const __m128 spread = _mm_set1_ps(obstacle_spread_m);
  const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi32(1);
  for (; c + 8 <= n; c += 8) {
    const __m128i counts = _mm_loadu_si128(reinterpret_cast<const __m128i*>(stats.points.data() + c));
    const auto state_of = [&](std::size_t half) noexcept {
      const std::size_t i = c + 4 * half;
      const __m128i wide_counts = half == 0 ? _mm_unpacklo_epi16(counts, zero) : _mm_unpackhi_epi16(counts, zero);
      const __m128i ground = _mm_and_si128(_mm_cmpgt_epi32(wide_counts, zero), one);
      const __m128 wide = _mm_cmpgt_ps(_mm_sub_ps(_mm_loadu_ps(stats.max_z.data() + i), _mm_loadu_ps(stats.min_z.data() + i)), spread);
      return _mm_add_epi32(ground, _mm_and_si128(ground, _mm_castps_si128(wide)));
    };
    const __m128i bytes = _mm_packus_epi16(_mm_packs_epi32(state_of(0), state_of(1)), zero);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(cell_state.data() + c), bytes);
  }
#endif
  for (; c < n; ++c) {
    CellState s = CellState::kUnknown;
    if (stats.points[c] > 0) {
      s = (stats.max_z[c] - stats.min_z[c] > obstacle_spread_m) ? CellState::kObstacle : CellState::kGround;
    }
    cell_state[c] = static_cast<uint8_t>(s);
  }
}

}  // namespace drivable::pipeline
