// The grid that leaves the daemon (CellClass per cell, ground height, drivable probability) from the perception
// buffers of one frame.
#pragma once

#include "pipeline/stages/stage.h"

namespace drivable::pipeline {

// Per cell, first match wins: obstacle cell -> kObstacle; step (kerb) cell -> kGroundNotDrivable; drivable -> kDrivable; observed ground (a ground cell of
// the Max-Min map or a point labelled ground) -> kGroundNotDrivable; else kUnknown. height_m = ground model where
// known (NaN elsewhere), confidence = drivable probability. `height_limit_m` is H of Eq. 5.
void write_output_grid(const PerceptionBuffers& buffers, float height_limit_m, OutputGrid& grid) noexcept;

}  // namespace drivable::pipeline
