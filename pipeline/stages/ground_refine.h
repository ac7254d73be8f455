// Refinements of the Eq. 4 point labels (extensions, docs/perception.md): points that stand well above the lowest
// ground model around them are obstacles (the foot of a wall or a car body seen by a single sparse beam, which the
// Max-Min map takes for a flat ground cell), and points outside the elevation map get a label from the ground
// points below them in the same range-map column.
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {

struct GroundRefineParams {
  // A ground point more than this above the lowest model height within `floor_radius_cells` of its cell is an
  // obstacle, metres (above a kerb, 0.15 m, and short vegetation; below a car's sill or a wall seen 0.3 m up).
  float max_rise_m = 0.25f;
  int floor_radius_cells = 2;
  // Beyond the map: a point continues the column's ground when its height stays within point_ground_m of the line
  // through the last two ground points below it, plus this much per metre of horizontal distance from the last one.
  float beyond_grade = 0.02f;
  float max_beyond_slope = 0.15f;  // the line's slope is clamped to this (rise over run)
  // split_obstacle_cells only splits Max-Min obstacle cells whose spread exceeds this, metres (kerb cells stay).
  float tall_spread_m = 0.5f;
};

// Relabels the ground points (PointLabel::kGround) that stand more than params.max_rise_m above the lowest positive
// G within params.floor_radius_cells of their cell as obstacles and moves them from cell_ground_points to
// cell_obstacle_points. `floor` (one float per cell) and `stamp` (one entry per cell) are scratch kept between calls;
// `scan` must differ from the value of the previous call (wrap-around is handled). Returns the points relabelled.
int reject_raised_ground(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const float> g,
                         int rows, int cols, const GroundModelParams& model, const GroundRefineParams& params,
                         std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                         std::span<uint16_t> cell_obstacle_points, std::span<float> floor, std::span<uint32_t> stamp,
                         uint32_t scan) noexcept;

// In a Max-Min obstacle cell taller than params.tall_spread_m (a wall or a car, not a kerb) only the points within
// model.low_band_m (vh_th) of the cell's lowest point can be ground: a ground point higher up (the foot of a wall, a
// car's sill within Z_th of the model) becomes an obstacle and is moved between the cell counts. Returns the points
// relabelled.
int split_obstacle_cells(const PointsView& points, std::span<const int32_t> pixel_cell,
                         std::span<const uint8_t> cell_state, std::span<const float> cell_min_z,
                         std::span<const float> cell_max_z, const GroundModelParams& model,
                         const GroundRefineParams& params, std::span<uint8_t> point_label,
                         std::span<uint16_t> cell_ground_points, std::span<uint16_t> cell_obstacle_points) noexcept;

// One cell's cached window floor for label_and_refine_points: the lowest positive G within floor_radius_cells, valid
// when stamp equals the scan number.
struct FloorEntry {
  float floor = 0.0f;
  uint32_t stamp = 0;
};

// label_points, reject_raised_ground and split_obstacle_cells in one pass over the points: every point goes through
// Eq. 4 and the two refinements in that order, so the labels are theirs, and the cell counts are those of the
// final labels, which are theirs too unless a cell holds 32768 points or more (their counts saturate part way), in
// which case this falls back to the three passes. `floor_cache` (one entry per cell) is kept between calls; `scan`
// must differ from the value of the previous call (0 disables the cache). Returns the number of ground points.
int label_and_refine_points(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const float> g,
                            int rows, int cols, std::span<const uint8_t> cell_state,
                            std::span<const float> cell_min_z, std::span<const float> cell_max_z,
                            const GroundModelParams& model, const GroundRefineParams& params,
                            std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                            std::span<uint16_t> cell_obstacle_points, std::span<FloorEntry> floor_cache,
                            uint32_t scan) noexcept;

// label_and_refine_points for cell_ground_points and cell_obstacle_points that are 0 on entry (the caller cleared
// them, e.g. only where the last scan left counts): the same labels and counts.
int label_and_refine_points_cleared(const PointsView& points, std::span<const int32_t> pixel_cell,
                                    std::span<const float> g, int rows, int cols, std::span<const uint8_t> cell_state,
                                    std::span<const float> cell_min_z, std::span<const float> cell_max_z,
                                    const GroundModelParams& model, const GroundRefineParams& params,
                                    std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                                    std::span<uint16_t> cell_obstacle_points, std::span<FloorEntry> floor_cache,
                                    uint32_t scan) noexcept;

// label_and_refine_points_cleared followed by discount_overhead_obstacles (overhead.h) with `clearance_m`, in one pass
// over the points: an obstacle point more than clearance_m above the ground model of its cell (G > 0) keeps its
// label but is not counted in cell_obstacle_points. The same labels and counts as the two calls, which it makes as
// they are when some count or the number of points taken out reaches 2^14 (only then can a cell hold the 65535
// points where their counts saturate). Returns the number of ground points.
int label_refine_discount_cleared(const PointsView& points, std::span<const int32_t> pixel_cell,
                                  std::span<const float> g, int rows, int cols, std::span<const uint8_t> cell_state,
                                  std::span<const float> cell_min_z, std::span<const float> cell_max_z,
                                  const GroundModelParams& model, const GroundRefineParams& params, float clearance_m,
                                  std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                                  std::span<uint16_t> cell_obstacle_points, std::span<FloorEntry> floor_cache,
                                  uint32_t scan) noexcept;

// Points with a return but outside the elevation map (pixel_cell < 0, range > 0) get ground or obstacle: walking each
// range-map column from the lowest beam up (rows by ascending elevation), such a point is ground when it lies within
// model.point_ground_m + params.beyond_grade * run of the line through the last two ground points below it (run =
// horizontal distance from the last one; slope clamped to params.max_beyond_slope); otherwise obstacle. With fewer
// than two ground points below it is an obstacle. Returns the points labelled ground.
// `columns` is scratch of at least `cols` entries.
struct ColumnGround {
  float d1 = 0.0f, z1 = 0.0f, d2 = 0.0f, z2 = 0.0f;  // the last two ground points: horizontal distance, height
  int seen = 0;
  int last_outside = -1;  // the column's last row with a point outside the map: rows past it need no walk
  int active = -1;        // entry k: the k-th column (ascending) with a point outside the map
};
int label_beyond_map(const PointsView& points, std::span<const int32_t> pixel_cell, int rows, int cols,
                     const GroundModelParams& model, const GroundRefineParams& params,
                     std::span<uint8_t> point_label, std::span<ColumnGround> columns) noexcept;

}  // namespace drivable::pipeline
