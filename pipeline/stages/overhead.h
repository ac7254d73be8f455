// Overhead structure (extension E7, docs/perception.md): bridges, gantries and branches that the vehicle passes under
// are not obstacles. A point is overhead when it stands more than `clearance_m` above the lowest point of its cell
// (for the Max-Min spread) or above the ground model of its cell (for the obstacle-point count of choice 6).
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {

// Recomputes stats.max_z of every cell that has points from its points no higher than min_z + clearance_m, so the
// Max-Min spread sees only what the vehicle could hit. Returns the overhead points left out.
int clip_overhead_spread(const PointsView& points, std::span<const int32_t> pixel_cell, float clearance_m,
                         const CellStats& stats) noexcept;

// Obstacle points (PointLabel::kObstacle) more than clearance_m above the ground model of their cell (G > 0) are
// taken out of cell_obstacle_points; they keep their label. Returns the points taken out.
int discount_overhead_obstacles(const PointsView& points, std::span<const int32_t> pixel_cell,
                                std::span<const float> g, const GroundModelParams& model, float clearance_m,
                                std::span<const uint8_t> point_label,
                                std::span<uint16_t> cell_obstacle_points) noexcept;

}  // namespace drivable::pipeline
