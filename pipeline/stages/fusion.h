// Drivable-area fusion (double-projection paper, Section 5): M1 = the previous drivable area moved by the ego
// motion, M2 = road area, M3 = reachable area, M4 = M2 and M3. Bayesian decision (Eqs. 24-25) with posteriors
// re-estimated from each result (Eqs. 26-29) and smoothed over a window of scans (Eq. 30), or the voting baseline
// (Eq. 32). All maps are binary, one byte per cell, on the same grid.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "pipeline/stages/stage.h"

namespace drivable::pipeline {

inline constexpr int kClassifiers = 4;  // M1..M4

// P(psi_k | x_i = psi_j): index [i][j][k], i = classifier 0..3 (M1..M4), j = 0 when M_i = 1 (x_i = psi_1), 1 when
// M_i = 0, k = 0 drivable (psi_1), 1 not drivable (psi_2).
struct Posteriors {
  std::array<std::array<std::array<double, 2>, 2>, kClassifiers> p{};
  // Start values (docs/perception.md): every classifier is right with probability `right`.
  static Posteriors uniform(double right) noexcept;
};

// Inputs of Eq. 26 from one decision. in_drivable[i][j] = cells of M with x_i = psi_j and A_d = 1;
// in_other[i][j] = cells of M with x_i = psi_j and A_d = 0.
struct FusionCounts {
  std::array<std::array<int64_t, 2>, kClassifiers> in_drivable{};
  std::array<std::array<int64_t, 2>, kClassifiers> in_other{};
  int64_t candidates = 0;  // sum of M = M1 | M2 | M3
  int64_t drivable = 0;    // sum of A_d
};

// Rigid motion between two scans: a point p of the current vehicle frame lies at R(yaw) p + (x, y) in the previous
// vehicle frame (metres, radians).
struct PlanarMotion {
  double x = 0.0, y = 0.0, yaw = 0.0;
  // previous^-1 * current; identity when either pose is invalid (vehicle assumed still).
  static PlanarMotion between(const EgoPose& previous, const EgoPose& current) noexcept;
};

// M1: every cell of `moved` takes the value of `previous` at the cell centre carried into the previous frame
// (nearest cell); 0 where that falls outside the grid.
void move_previous(std::span<const uint8_t> previous, const GridShape& grid, const PlanarMotion& motion,
                   std::span<uint8_t> moved) noexcept;

// The smallest box holding every non-zero cell of `a` or `b` inside `within` (empty when there is none); `b` may be
// empty (not read). Sixteen bytes per compare where SSE2 is there.
[[nodiscard]] CellBox set_cells_box(std::span<const uint8_t> a, std::span<const uint8_t> b, const GridShape& grid,
                                    const CellBox& within) noexcept;

// move_previous for a `previous` that is 0 outside `set`: writes every cell of the returned box and nothing outside
// it; the box holds every cell move_previous can set (outside it move_previous writes 0). Empty when `set` is.
CellBox move_previous_box(std::span<const uint8_t> previous, const GridShape& grid, const PlanarMotion& motion,
                          const CellBox& set, std::span<uint8_t> moved) noexcept;

// Eqs. 24-25 over M: A_d = 1 where p1 > p2; probability = p1 / (p1 + p2) inside M, 0 outside. Fills `counts`.
void bayes_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                  const Posteriors& posteriors, double lambda, std::span<uint8_t> drivable,
                  std::span<float> probability, FusionCounts& counts) noexcept;

// bayes_decide on the cells of `box` only, when M1, M2 and M3 are 0 outside it: the same values there, the same
// counts; nothing outside `box` is written (bayes_decide writes 0 there).
void bayes_decide_box(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                      const GridShape& grid, const CellBox& box, const Posteriors& posteriors, double lambda,
                      std::span<uint8_t> drivable, std::span<float> probability, FusionCounts& counts) noexcept;

// Eqs. 26-29: the posteriors implied by one decision, clamped to [min_p, max_p].
Posteriors estimate_posteriors(const FusionCounts& counts, double min_p, double max_p) noexcept;

// Eq. 30: the element-wise mean of `history` (the last estimates, newest included).
Posteriors mean_posteriors(std::span<const Posteriors> history) noexcept;

// Eq. 32: A_d = 1 where M1 + M2 + M3 >= v_th; probability = votes / 3.
void vote_decide(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3, int v_th,
                 std::span<uint8_t> drivable, std::span<float> probability) noexcept;
// vote_decide on the cells of `box` only (v_th >= 1: cells outside M are 0 and 0, which is what stays outside `box`).
void vote_decide_box(std::span<const uint8_t> m1, std::span<const uint8_t> m2, std::span<const uint8_t> m3,
                     const GridShape& grid, const CellBox& box, int v_th, std::span<uint8_t> drivable,
                     std::span<float> probability) noexcept;

}  // namespace drivable::pipeline
