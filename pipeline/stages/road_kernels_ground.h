// The per-pixel ground tests of road_candidates (road_candidates.h) for eight consecutive pixels of one beam: Eq. 8
// (no obstacle point among the four range-map neighbours within kEq8ReachM, 3D) and the slope limit to the ground
// points of the beams above and below. Per lane the operations of the one-pixel formulas in the same order (no FMA),
// so the SSE2, AVX2 and portable kernels give the same bits; a neighbour group whose labels hold no obstacle (no
// ground, for the slope) is not measured at all, which changes no result.
#pragma once

#include <cstddef>
#include <cstdint>

namespace drivable::pipeline {

// Eight pixels i0 .. i0 + 7 of one row, their left / right neighbours inside the row (no wrap), the rows above /
// below `row_stride` pixels away where has_up / has_down. Pointers are at pixel i0.
struct GroundTestRun {
  const float* x = nullptr;  // metres, the range map's points (road_candidates' frame)
  const float* y = nullptr;
  const float* z = nullptr;
  const uint8_t* label = nullptr;  // road_candidates' labels (PointLabel)
  std::ptrdiff_t row_stride = 0;   // columns of the range map
  bool has_up = false, has_down = false;
  float slope = 0.0f;        // tan of SmoothnessParams::max_slope_deg
  float tolerance_m = 0.0f;  // SmoothnessParams::slope_tolerance_m
};

// Bit lane set where pixel i0 + lane passes both tests. Picks AVX2 where the processor has it, else SSE2.
[[nodiscard]] unsigned run_ground_tests(const GroundTestRun& run) noexcept;

// The kernels behind it, for tests that compare them: portable per-lane code, SSE2 (portable where no SSE2), AVX2
// (only where avx2_available(), smoothness_angles.h; SSE2 where not compiled in).
[[nodiscard]] unsigned run_ground_tests_portable(const GroundTestRun& run) noexcept;
[[nodiscard]] unsigned run_ground_tests_sse2(const GroundTestRun& run) noexcept;
[[nodiscard]] unsigned run_ground_tests_avx2(const GroundTestRun& run) noexcept;

}  // namespace drivable::pipeline
