#include "pipeline/stages/step_filter.h"

#include <cmath>
#include <cstdlib>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::pipeline {
namespace {
// E18 applies within +-11 degrees of the vehicle's heading or its reverse (|x| >= 5 |y|), where a kerb seen by a
// ring steps along the ring, across the line of sight.
constexpr int kSeamConeRatio = 5;
}  // namespace

int drop_radial_fill_steps(std::span<const float> g, std::span<const uint16_t> cell_points, const GridShape& grid,
                           const GroundModelParams& params, std::span<uint8_t> step_cell) noexcept {
  return drop_radial_fill_steps(g, cell_points, grid, CellBox::whole(grid), params, step_cell);
}

int drop_radial_fill_steps(std::span<const float> g, std::span<const uint16_t> cell_points, const GridShape& grid,
                           const CellBox& box, const GroundModelParams& params, std::span<uint8_t> step_cell) noexcept {
  // Thresholds in the grey units of G (Eq. 5).
  const float step1 = params.max_step_m * 255.0f / params.height_limit_m;
  const float step2 = params.max_step2_m * 255.0f / params.height_limit_m;
  const auto at = [&](int r, int c) {
    return grid.contains(r, c) ? g[static_cast<std::size_t>(grid.index(r, c))] : 0.0f;
  };
  const auto steps = [](float a, float b, float limit) { return a > 0.0f && b > 0.0f && std::abs(a - b) > limit; };
  int cleared = 0;
  for (int r = box.row0; r < box.row1; ++r) {
    const int dx = std::abs(r - grid.vehicle_row);
    const auto one_cell = [&](int c) noexcept {
      const auto i = static_cast<std::size_t>(grid.index(r, c));
      if (!step_cell[i]) return;
      const bool ahead = dx >= std::abs(c - grid.vehicle_col);
      // E18: straight ahead and behind, a kerb along the road steps tangentially, so a radial step is a fill seam
      // there even on a cell with returns (a ring on a grade); further aside such a kerb may step radially.
      if (cell_points[i] != 0 && dx < kSeamConeRatio * std::abs(c - grid.vehicle_col)) return;
      const int tr = ahead ? 0 : 1, tc = ahead ? 1 : 0;
      const float h = g[i];
      if (steps(h, at(r - tr, c - tc), step1) || steps(h, at(r + tr, c + tc), step1) ||
          steps(h, at(r - 2 * tr, c - 2 * tc), step2) || steps(h, at(r + 2 * tr, c + 2 * tc), step2))
        return;
      step_cell[i] = 0;
      ++cleared;
    };
    int c = box.col0;
#if defined(__SSE2__)
    // Step cells are few: sixteen cells without one are skipped per compare. A cell's test reads g and cell_points
    // only, never the marks this pass clears, so the order of the cells does not matter.
    const uint8_t* marks = step_cell.data() + static_cast<std::size_t>(grid.index(r, 0));
    for (; c + 16 <= box.col1; c += 16) {
      const __m128i block = _mm_loadu_si128(reinterpret_cast<const __m128i*>(marks + c));
      if (_mm_movemask_epi8(_mm_cmpeq_epi8(block, _mm_setzero_si128())) == 0xFFFF) continue;
      for (int k = c; k < c + 16; ++k) one_cell(k);
    }
#endif
    for (; c < box.col1; ++c) one_cell(c);
  }
  return cleared;
}

}  // namespace drivable::pipeline
