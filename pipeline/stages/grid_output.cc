#include "pipeline/stages/grid_output.h"

#include <limits>

#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {

void write_output_grid(const PerceptionBuffers& b, float height_limit_m, OutputGrid& grid) noexcept {
  const std::size_t n = grid.cells();
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t c = 0; c < n; ++c) {
    CellClass cls = CellClass::kUnknown;
    if (b.obstacle_cell[c]) {
      cls = CellClass::kObstacle;
    } else if (b.step_cell[c]) {
      cls = CellClass::kGroundNotDrivable;
    } else if (b.drivable[c]) {
      cls = CellClass::kDrivable;
    } else if (b.cell_state[c] == static_cast<uint8_t>(CellState::kGround) || b.cell_ground_points[c] > 0) {
      cls = CellClass::kGroundNotDrivable;
    }
    grid.cls[c] = static_cast<uint8_t>(cls);
    const float g = b.ground_g[c];
    grid.height_m[c] = g > 0.0f ? height_from_g(g, height_limit_m) : kNaN;
    grid.confidence[c] = b.drivable_probability[c];
  }
}

}  // namespace drivable::pipeline
