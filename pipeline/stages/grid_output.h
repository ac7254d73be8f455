// The grid that leaves the daemon (CellClass per cell, ground height, drivable probability) from the perception
// buffers of one frame.
#pragma once

#include "pipeline/stages/stage.h"

namespace drivable::pipeline {

// Per cell, first match wins: obstacle cell -> kObstacle; step (kerb) cell -> kGroundNotDrivable; drivable -> kDrivable; observed ground (a ground cell of
// the Max-Min map or a point labelled ground) -> kGroundNotDrivable; else kUnknown. height_m = ground model where
// known (NaN elsewhere), confidence = drivable probability. `height_limit_m` is H of Eq. 5.
void write_output_grid(const PerceptionBuffers& buffers, float height_limit_m, OutputGrid& grid) noexcept;

// write_output_grid for a grid.height_m that is NaN outside `previous` (what the last call on this grid returned):
// the heights are computed inside buffers.ground_box only (the whole grid when it is not known; ground_g is 0, so
// the height NaN, outside it) and the rest of `previous` is set to NaN. The same grid; returns the box of heights
// computed, to pass as `previous` next time.
CellBox write_output_grid_box(const PerceptionBuffers& buffers, float height_limit_m, const CellBox& previous,
                              OutputGrid& grid) noexcept;

// Where the class layer and the confidence can differ from kUnknown and 0: the union of the boxes the elevation,
// ground and fusion stages leave (cell_box, count_box, ground_box, fused_box; the whole grid when one is unknown).
[[nodiscard]] CellBox output_classes_box(const PerceptionBuffers& buffers) noexcept;

// Boxes of an OutputGrid outside which cls is kUnknown, confidence 0 (classes) and height_m NaN (heights).
struct OutputBoxes {
  CellBox classes, heights;
};

// write_output_grid for a grid that is empty outside `previous` (what the last call on this grid returned): every
// layer is computed in its box only (classes: output_classes_box; heights: as write_output_grid_box) and the rest of
// `previous` is reset to the empty values. The same grid; returns the boxes to pass as `previous` next time.
OutputBoxes write_output_grid_boxes(const PerceptionBuffers& buffers, float height_limit_m, const OutputBoxes& previous,
                                    OutputGrid& grid) noexcept;

}  // namespace drivable::pipeline
