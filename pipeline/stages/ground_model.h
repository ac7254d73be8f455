// The ground model of the double-projection paper (Section 3.2): the reference matrix G (Eq. 5), the dilation that
// fills unknown cells (Eq. 6), the extremum filter (Eq. 7) and the point labels ground / obstacle (Eq. 4).
//
// G stores a height as a grey value: g = 255 / H * (z + H / 2), so [-H/2, H/2] metres maps to [0, 255] and 0 means
// "no information". G is kept in float (not quantised to 8 bits, which would be 2 cm steps at H = 5 m).
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/front_simd.h"

namespace drivable::pipeline {

struct GroundModelParams {
  float height_limit_m = 5.0f;   // H
  float low_band_m = 0.05f;      // vh_th
  float point_ground_m = 0.15f;  // Z_th, Eq. 4 and Eq. 8
  int offset_near = 3;           // Eq. 7 cross-neighbourhood offsets, cells
  int offset_far = 7;
  // Extension (docs/perception.md): cells whose model heights differ by more than max_step_m from a 4-neighbour, or by
  // more than max_step2_m from the cell two apart in a row or column, are steps (kerbs), metres.
  float max_step_m = 0.06f;
  float max_step2_m = 0.09f;
};

[[nodiscard]] inline float g_from_height(float z_m, float height_limit_m) noexcept {
  return 255.0f / height_limit_m * (z_m + 0.5f * height_limit_m);
}
[[nodiscard]] inline float height_from_g(float g, float height_limit_m) noexcept {
  return g * height_limit_m / 255.0f - 0.5f * height_limit_m;
}

// Eq. 5 for every ground cell: the mean height of the points within vh_th of the cell minimum, as a grey value.
// Obstacle and unknown cells, and cells whose value is not positive (below -H/2), get 0; values above 255 (ground
// higher than H/2 over the vehicle, a hill ahead) are kept. `low_count` is scratch (one
// entry per cell).
void init_reference(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const uint8_t> cell_state,
                    std::span<const float> cell_min_z, const GroundModelParams& params, std::span<uint16_t> low_count,
                    std::span<float> g) noexcept;

// init_reference for a reused g / low_count pair: on entry both are zero except at the first `previous` cells of
// `touched` (as the last call left them), which are cleared instead of the whole grid; on return `touched` lists the
// cells with a low point (the only cells where either is non-zero) and the count is returned. `touched` needs one entry
// per cell at most (sized to the grid, it never overflows). Same g as init_reference.
std::size_t init_reference_touched(const PointsView& points, std::span<const int32_t> pixel_cell,
                                   std::span<const uint8_t> cell_state, std::span<const float> cell_min_z,
                                   const GroundModelParams& params, std::span<uint16_t> low_count, std::span<float> g,
                                   std::span<int32_t> touched, std::size_t previous) noexcept;

// Eq. 6: every cell with src == 0 takes the minimum positive value of its 24-neighbourhood (5 x 5 window), other
// cells are copied. `scratch` holds one value per cell. src and dst must not alias.
void dilate_unknown(std::span<const float> src, int rows, int cols, std::span<float> scratch,
                    std::span<float> dst) noexcept;

// dilate_unknown for a src that is 0 outside `box`: writes dst only inside box.grown(2) (returned; outside it
// dilate_unknown's result is 0) and leaves the rest of dst alone. `scratch` holds at least 5 * cols values.
CellBox dilate_unknown_box(std::span<const float> src, const GridShape& grid, const CellBox& box,
                           std::span<float> scratch, std::span<float> dst) noexcept;

// Eq. 7: a positive cell that is the maximum or the minimum (ties count) of the positive values of its cross
// neighbourhood {(i, j +- a), (i +- a, j) | a in {near, far}} is replaced by the average of those values weighted by
// (|v - v_ave| + xi)^-2. Cells with fewer than two positive neighbours are copied. src and dst must not alias.
// Computed in float with the neighbours taken in the order (i, j + a), (i + a, j) for a = -far, -near, near, far
// (sum, mean, then weights and weighted sum); the vector and one-cell paths give that result bit for bit.
void extremum_filter(std::span<const float> src, int rows, int cols, int offset_near, int offset_far,
                     std::span<float> dst) noexcept;

// extremum_filter for a src that is 0 outside `box`: writes dst only inside `box` (outside it extremum_filter's
// result is 0) and leaves the rest of dst alone. The same values bit for bit.
void extremum_filter_box(std::span<const float> src, const GridShape& grid, const CellBox& box, int offset_near,
                         int offset_far, std::span<float> dst) noexcept;

// extremum_filter and extremum_filter_box with the vector kernel chosen (FrontSimd::kAvx2 runs eight cells per step
// where the processor has AVX2, else the SSE2 path; the two-argument-shorter forms take front_simd_best()). Every
// choice gives the same bits.
void extremum_filter(std::span<const float> src, int rows, int cols, int offset_near, int offset_far,
                     std::span<float> dst, FrontSimd simd) noexcept;
void extremum_filter_box(std::span<const float> src, const GridShape& grid, const CellBox& box, int offset_near,
                         int offset_far, std::span<float> dst, FrontSimd simd) noexcept;

// Eq. 4: a point is ground when |M_g(x, y) - z| < Z_th with M_g from G of its cell; a point in a cell with G = 0 is an
// obstacle. Also counts the labels per cell. Returns the number of ground points.
int label_points(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const float> g,
                 const GroundModelParams& params, std::span<uint8_t> point_label,
                 std::span<uint16_t> cell_ground_points, std::span<uint16_t> cell_obstacle_points) noexcept;

// Obstacle cells for reachability and output (docs/perception.md): Max-Min obstacle cells, and cells where Eq. 4
// obstacle points outnumber ground points. obstacle[c] = 1 or 0.
void mark_obstacle_cells(std::span<const uint8_t> cell_state, std::span<const uint16_t> cell_ground_points,
                         std::span<const uint16_t> cell_obstacle_points, std::span<uint8_t> obstacle) noexcept;

// Steps (kerbs): for every pair of 4-neighbours with G > 0 whose heights differ by more than params.max_step_m, and
// every pair two apart in a row or column that differ by more than params.max_step2_m, the cells of the pair (and
// the one between) that stand more than half the threshold above the pair's lower end are marked. The lower side of
// a step stays unmarked; a ramp-like kerb face in between is marked.
// Returns the number of marked cells.
int mark_steps(std::span<const float> g, int rows, int cols, const GroundModelParams& params,
               std::span<uint8_t> step) noexcept;

// mark_steps for a g that is 0 outside `box`: writes step only inside `box` (outside it mark_steps gives 0) and
// leaves the rest of step alone. Returns the number of marked cells.
int mark_steps_box(std::span<const float> g, const GridShape& grid, const CellBox& box, const GroundModelParams& params,
                   std::span<uint8_t> step) noexcept;
// mark_steps_box with the vector kernel of the flag pass chosen (FrontSimd::kAvx2: eight cells per step where the
// processor has AVX2); the same marks for every choice.
int mark_steps_box(std::span<const float> g, const GridShape& grid, const CellBox& box, const GroundModelParams& params,
                   std::span<uint8_t> step, FrontSimd simd) noexcept;

// The bounding box of the cells listed in `cells` (flat indices of `grid`); empty for an empty list.
[[nodiscard]] CellBox box_of_cells(std::span<const int32_t> cells, const GridShape& grid) noexcept;

// Ground above H/2 (G > 255, docs/perception.md choice 2) is kept only where a drivable grade from the vehicle could
// reach it: its height over the vehicle at most max_grade x its cell centre's distance (a hill ahead, not the top of
// a wall or a rack that one ring hit). Other such cells of `cells` get 0.
inline constexpr float kHighGroundGrade = 0.15f;  // a steep road's grade, kept on average from the vehicle
void drop_steep_high_ground(const GridShape& grid, float height_limit_m, float max_grade, std::span<const int32_t> cells,
                            std::span<float> g) noexcept;

}  // namespace drivable::pipeline
