// The angle term of Eq. 9 (double-projection paper, Section 4) for several range-map pixels at once: per pixel, the
// sum of the angles between p -> L_n and p -> R_n over its pairs n, nearest first. Lane-parallel over pixels so that
// every lane does exactly the operations (and the summation order) of the one-pixel path in road_candidates.cc:
// the results are bit-identical whichever instruction set runs them.
#pragma once

#include <array>
#include <cstdint>

#include "pipeline/stages/road_candidates.h"

namespace drivable::pipeline {

inline constexpr int kAngleLanes = 8;  // pixels per batch (one AVX2 register, two SSE2 registers)

// Vectors p -> L_n (a) and p -> R_n (b), metres, indexed [pair][lane]. Pairs and lanes a pixel does not use must
// hold zero vectors: they give an angle of exactly 0 and leave the sums unchanged.
struct AngleBatch {
  using Plane = std::array<std::array<float, kAngleLanes>, kMaxSmoothnessNeighbours>;
  alignas(32) Plane ax, ay, az, bx, by, bz;
};

using AngleSums = std::array<float, kAngleLanes>;

// Gaps between consecutive neighbours of each side, metres, indexed [gap][lane].
struct GapBatch {
  alignas(32) AngleBatch::Plane left, right;
};

// Per lane: s_d of Eq. 9 when both sides have `gaps` gaps (>= 2): the square root of the smaller population
// variance, each computed as in the one-pixel path (sum in order, mean, sum of squared deviations in order).
void side_deviations(const GapBatch& batch, int gaps, AngleSums& s_d) noexcept;

// Per lane: s_d of Eq. 9 with left_gaps[lane] gaps on the left and right_gaps[lane] on the right (each clamped to
// kMaxSmoothnessNeighbours): the smaller population variance of the two sides, a side with fewer than two gaps
// counting as +inf, then the square root; per lane the operations of the one-pixel path (gap_variance and
// side_deviation in road_candidates.cc). Entries at or beyond a lane's count do not count (they may hold anything).
using GapCounts = std::array<int, kAngleLanes>;
void side_deviations_counted(const GapBatch& batch, const GapCounts& left_gaps, const GapCounts& right_gaps,
                             AngleSums& s_d) noexcept;
// The kernels behind it (picked as angle_sums picks), for tests that check they agree bit for bit;
// side_deviations_counted_avx2 only where avx2_available() (SSE2 where not compiled in), the SSE2 one is portable
// scalar code where no SSE2.
void side_deviations_counted_sse2(const GapBatch& batch, const GapCounts& left_gaps, const GapCounts& right_gaps,
                                  AngleSums& s_d) noexcept;
void side_deviations_counted_avx2(const GapBatch& batch, const GapCounts& left_gaps, const GapCounts& right_gaps,
                                  AngleSums& s_d) noexcept;

// Per lane: sum over n < pairs (clamped to [0, kMaxSmoothnessNeighbours]) of acos(a_n . b_n / (|a_n| |b_n|)), the
// cosine of a zero vector taken as 1; acos is the Abramowitz & Stegun 4.4.45 approximation (error < 1e-4 rad).
// Picks the AVX2 kernel when the processor has it, else SSE2 (x86-64 baseline), else portable scalar code.
void angle_sums(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept;

// The kernels behind angle_sums, for tests that check they agree bit for bit. angle_sums_avx2 must only be called
// when avx2_available() is true.
void angle_sums_scalar(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept;
void angle_sums_sse2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept;  // scalar where no SSE2
void angle_sums_avx2(const AngleBatch& batch, int pairs, AngleSums& sums) noexcept;  // SSE2 where not x86
[[nodiscard]] bool avx2_available() noexcept;

// Eight consecutive pixels of one row (x, y, z point at the first pixel's coordinates, metres) whose pair n is the
// pixels at -+ step * (n + 1) columns: angle_sums of the vectors p -> L_n = v[-off] - v[0], p -> R_n = v[off] - v[0]
// (off = step * (n + 1)), taken from the coordinates directly rather than from an AngleBatch (no store and reload
// of the vectors); per lane the same operations as angle_sums, so the sums are bit-identical to filling a batch
// with those differences. The caller guarantees that v[-step * pairs] .. v[7 + step * pairs] exist.
struct RunCoordinates {
  const float* x;
  const float* y;
  const float* z;
};
void run_angle_sums(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept;
void run_angle_sums_sse2(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept;  // scalar where no SSE2
void run_angle_sums_avx2(const RunCoordinates& v, int step, int pairs, AngleSums& sums) noexcept;  // only with AVX2

// Up to kAngleLanes pixels of any beams with their pairs given as pixel indices: centre[lane], and for n <
// pairs[lane] the pair left[n][lane], right[n][lane]. Entries of pairs a lane does not use are not read; a lane with
// pairs 0 (an unused lane) must hold a valid centre index.
struct IndexBatch {
  using Plane = std::array<std::array<int32_t, kAngleLanes>, kMaxSmoothnessNeighbours>;
  alignas(32) std::array<int32_t, kAngleLanes> centre;
  alignas(32) GapCounts pairs;  // each in [0, kMaxSmoothnessNeighbours]
  alignas(32) Plane left, right;
};

// angle_sums of the AngleBatch these indices describe (vectors v[left] - v[centre], v[right] - v[centre] for n <
// pairs[lane], zero vectors beyond; `most` = the largest pairs[lane]): bit for bit, without filling the batch when
// the AVX2 kernel runs (it gathers the coordinates, masked by the pair counts).
void gathered_angle_sums(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept;
void gathered_angle_sums_sse2(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept;
void gathered_angle_sums_avx2(const RunCoordinates& v, const IndexBatch& batch, int most, AngleSums& sums) noexcept;

// The decision on those sums: bit lane set where pi - sums[lane] / pairs < threshold_rad (s_a of Eq. 9 below
// S_ath; the division and subtraction of the one-pixel path), pairs >= 1. The AVX2 kernel decides in-register.
unsigned run_angle_candidates(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept;
unsigned run_angle_candidates_sse2(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept;
unsigned run_angle_candidates_avx2(const RunCoordinates& v, int step, int pairs, float threshold_rad) noexcept;

// side_deviations for eight consecutive ground points whose gap k (k < gaps) is left[lane - step * (k + 1)] on the
// left and right[lane + step * (k + 1)] on the right, read in place; the same operations per lane.
void run_side_deviations(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept;
void run_side_deviations_sse2(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept;
void run_side_deviations_avx2(const float* left, const float* right, int step, int gaps, AngleSums& s_d) noexcept;

}  // namespace drivable::pipeline
