#include "pipeline/stages/overhead.h"

#include <algorithm>

namespace drivable::pipeline {

int clip_overhead_spread(const PointsView& points, std::span<const int32_t> pixel_cell, float clearance_m,
                         const CellStats& stats) noexcept {
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    stats.max_z[c] = stats.min_z[c];
  }
  int overhead = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    const float z = points.z[i];
    if (z - stats.min_z[c] > clearance_m) {
      ++overhead;
      continue;
    }
    stats.max_z[c] = std::max(stats.max_z[c], z);
  }
  return overhead;
}

int discount_overhead_obstacles(const PointsView& points, std::span<const int32_t> pixel_cell,
                                std::span<const float> g, const GroundModelParams& model, float clearance_m,
                                std::span<const uint8_t> point_label,
                                std::span<uint16_t> cell_obstacle_points) noexcept {
  int taken = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (point_label[i] != static_cast<uint8_t>(PointLabel::kObstacle) || pixel_cell[i] < 0) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    if (!(g[c] > 0.0f) || points.z[i] - height_from_g(g[c], model.height_limit_m) <= clearance_m) continue;
    if (cell_obstacle_points[c] > 0) --cell_obstacle_points[c];
    ++taken;
  }
  return taken;
}

}  // namespace drivable::pipeline
