// Per-ring kernels of E20's vegetation marking (vegetation.h): the compaction of a range-map row into its returns,
// the jump test along the ring, and the neighbour links and tangential steps of a stretch of returns. Each has a
// vector path (SSE2, the x86-64 baseline; gather_ring and find_jumps also AVX2 where the CPU has it, checked at load
// time) that computes exactly what the one-return form does, operation for operation in the same order (no fused
// multiply-add on either), so the marked cells do not depend on the path.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace drivable::pipeline {

// The second-difference test of E20: the middle of three ring neighbours jumps when |z - mean of the other two| >
// max(jump_m, noise_scale x (sensor_height - z) / range), compared without the division (metres; z up).
struct JumpTest {
  float jump_m = 0.015f;
  float noise_scale = 0.03f;  // noise_jumps x range_noise_m
  float sensor_height_m = 1.8f;
  [[nodiscard]] bool jumps(float z_prev, float z, float z_next, float range) const noexcept {
    const float mid = 0.5f * (z_prev + z_next);
    const float noise = noise_scale * std::max(sensor_height_m - z, 0.0f);
    return std::abs(z - mid) * range > std::max(jump_m * range, noise);
  }
};

// The returns of one range-map row in column order: the columns with range > 0 (NaN is no return) and a cell in
// the map (cell >= 0). Writes their pixel indices (first_pixel + column) and their z and range, contiguous; returns
// how many. Each output holds at least `cols` values.
int gather_ring(const float* range_row, const float* z_row, const int32_t* cell_row, int cols, int32_t first_pixel,
                int32_t* pixel, float* z, float* range) noexcept;

// The returns 1..n-2 of a ring (z and range as gather_ring writes them) that jump against their two neighbours,
// in increasing order into jump_at (room for n values); returns how many.
int find_jumps(const float* z, const float* range, int n, const JumpTest& test, int32_t* jump_at) noexcept;

// The SSE2 forms of gather_ring and find_jumps, which those run where the CPU has no AVX2 (for tests: both forms
// must give the same), and whether the AVX2 forms run.
int gather_ring_sse2(const float* range_row, const float* z_row, const int32_t* cell_row, int cols,
                     int32_t first_pixel, int32_t* pixel, float* z, float* range) noexcept;
int find_jumps_sse2(const float* z, const float* range, int n, const JumpTest& test, int32_t* jump_at) noexcept;
[[nodiscard]] bool ring_kernels_use_avx2() noexcept;

// Links between consecutive returns of a stretch: for k >= 1, along[k] = |x[k-1] y[k] - y[k-1] x[k]| / max(rho[k],
// 0.1 m) (the tangential part of the step, metres) and linked[k] = 1 when along[k] <= max_gap_m, |rho[k] - rho[k-1]|
// <= max_radial_m and |z[k] - z[k-1]| <= max_step_m, else 0 (rho: horizontal range). along[0] and linked[0] are not
// written. rho is scratch of n values.
struct LinkLimits {
  float max_gap_m = 0.3f;
  float max_radial_m = 3.0f;
  float max_step_m = 0.5f;
};
void ring_links(const float* x, const float* y, const float* z, int n, const LinkLimits& limits, float* rho,
                float* along, uint8_t* linked) noexcept;

}  // namespace drivable::pipeline
