// Road candidates of the double-projection paper, Section 4 (the per-pixel part of the road labelling): the
// ground-model constraint on a point and its four range-map neighbours (Eq. 8) and the distance and angle
// smoothness along the beam (Eq. 9). Range-map index = row * cols + col, rows = beams by ascending elevation,
// columns wrap around. The rest of the road labelling (thresholds, components, road area) is road_labelling.h.
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"

namespace drivable::pipeline {

// Upper bound of the per-beam column stride of the Eq. 9 neighbours (road_labelling.h: neighbour_strides).
inline constexpr int kMaxNeighbourStride = 16;

struct SmoothnessParams {
  float angle_threshold_rad = 0.75f;  // S_ath
  int neighbours = 10;                // columns searched on each side of the point for L and R
  // Extension (docs/perception.md): the point and its ground neighbours in the beams above and below must lie on a
  // surface no steeper than this, which removes the faces of curbs and kerb-like steps.
  float max_slope_deg = 15.0f;
  float slope_tolerance_m = 0.02f;
  // L and R of a beam are taken every `stride` columns (neighbour_strides), so that neighbours are at least this
  // far apart on flat ground, metres. At about the range noise (1-2 cm on the supported models) and below, the
  // directions p -> L_n, p -> R_n of Eq. 9 are noise, and the near beams of a dense sensor (RS-Helios: 4.6 mm between
  // columns at -53.7 deg) failed S_ath on half their pixels (docs/perception.md).
  float min_neighbour_spacing_m = 0.02f;
};

// Eq. 9 for one point given its ground neighbours on each side, nearest first (left[k], right[k] are pixel indices).
// s_d is the smaller standard deviation of the gaps between consecutive neighbours of one side (a side with fewer
// than three points does not count; +inf when neither has three); s_a = pi - mean angle between p->L_n and p->R_n
// over n < min(n_l, n_r) (+inf when a side is empty). The paper's s_d is a variance; its threshold is a distance,
// so the standard deviation is compared (docs/perception.md).
struct Smoothness {
  float s_d = 0.0f;
  float s_a = 0.0f;
};
Smoothness beam_smoothness(const PointsView& points, int32_t centre, std::span<const int32_t> left,
                           std::span<const int32_t> right) noexcept;

// Road candidates: the pixel is ground and none of its four range-map neighbours within kEq8ReachM (3D) is an
// obstacle point (Eq. 8 is Eq. 4 with the same model; docs/perception.md choice 7a), s_d < s_dth[row], s_a < S_ath (Eq. 9), and the slope to the ground
// neighbours in the beams above and below stays within params.max_slope_deg. L and R of a pixel in row r are the
// ground points met stepping stride[r] columns or more at a time, within neighbours x stride[r] columns (stride 1:
// the nearest ground points, as in the paper); s_dth should then be stride[r] times the one-column threshold.
// `index_scratch` holds 3 * cols entries, `gap_scratch` 2 * cols. Returns the number of candidates.
// The labels road_candidates takes, per pixel: PointLabel::kNone outside the map (pixel_cell < 0: those points
// take no part), kObstacle for a ground point on a step (kerb) cell (it is not road and blocks its neighbours as an
// obstacle point does, Eq. 8), else point_label. All spans but step_cell (one entry per cell) have one entry per pixel.
void road_input_labels(std::span<const int32_t> pixel_cell, std::span<const uint8_t> point_label,
                       std::span<const uint8_t> step_cell, std::span<uint8_t> out) noexcept;

inline constexpr int kMaxSmoothnessNeighbours = 32;  // upper bound of SmoothnessParams::neighbours
inline constexpr float kEq8ReachM = 0.3f;           // metres
int road_candidates(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                    std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                    std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                    std::span<uint8_t> candidate) noexcept;

// road_candidates for the rows [row_begin, row_end) only (clamped to [0, rows)): their candidate bytes are cleared
// and decided, the other rows' are not touched. A row reads only the labels of itself and the rows beside it and
// writes only its own bytes, so ranges that split [0, rows) give road_candidates' candidates bit for bit (the
// returned counts add up) and may run at the same time on two threads, each with its own scratch (of the sizes
// road_candidates takes).
int road_candidates_rows(const PointsView& points, std::span<const uint8_t> point_label, int rows, int cols,
                         std::span<const float> s_dth, std::span<const int32_t> stride, const SmoothnessParams& params,
                         int row_begin, int row_end, std::span<int32_t> index_scratch, std::span<float> gap_scratch,
                         std::span<uint8_t> candidate) noexcept;

}  // namespace drivable::pipeline
