// Runs of pixels without an elevation-map cell (pixel_cell < 0: no return, or outside the map). They come in long
// stretches (beams above the horizon, the sky behind the street), which the per-point passes of the ground stage
// skip sixteen pixels per step instead of testing each.
#pragma once

#include <cstddef>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace drivable::pipeline {

// The first index k in [i, n) with cell[k] >= 0, or n.
[[nodiscard]] inline std::size_t next_mapped_pixel(const int32_t* cell, std::size_t i, std::size_t n) noexcept {
  if (i < n && cell[i] >= 0) return i;  // inside a run of mapped pixels
#if defined(__SSE2__)
  for (; i + 16 <= n; i += 16) {
    const auto at = [&](std::size_t k) noexcept { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(cell + k)); };
    // Lane k of the AND holds the sign of cells k, k + 4, k + 8 and k + 12 together.
    const __m128i all = _mm_and_si128(_mm_and_si128(at(i), at(i + 4)), _mm_and_si128(at(i + 8), at(i + 12)));
    if (_mm_movemask_ps(_mm_castsi128_ps(all)) != 0xF) break;
  }
#endif
  while (i < n && cell[i] < 0) ++i;
  return i;
}

}  // namespace drivable::pipeline
