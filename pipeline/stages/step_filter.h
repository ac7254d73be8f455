// Extension E11 (docs/perception.md): steps (kerb cells, E1) that are only the seam of two fills. The dilation of
// Eq. 6 fills the unknown cells between two rings from both sides; on a grade or rough ground the two fills meet
// with a jump of the height change between the rings (0.3 m between VLP-16 rings 2 m apart on a 15 % grade), and
// E1 marks a "kerb" across the road. A kerb along the road shows as a step *across* the line of sight (tangential);
// a fill seam lies *along* it (radial). So a step cell with no return of its own is kept only when its model height
// steps against a tangential neighbour.
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/perception_buffers.h"

namespace drivable::pipeline {

// Clears step_cell[c] for the step cells without returns (cell_points == 0) whose model height g differs from
// neither tangential neighbour by more than params.max_step_m, nor from either cell two apart tangentially by more
// than params.max_step2_m. Extension E18: within +-11 degrees of straight ahead or behind (|x| >= 5 |y|) the same
// holds for cells with returns (a ring on a grade meets the fill from the next ring; a kerb along the road steps
// tangentially there). Tangential = along the grid column (y) where the cell lies more ahead/behind than aside
// of the vehicle (|x| >= |y|), along the row (x) otherwise. Returns the cells cleared.
int drop_radial_fill_steps(std::span<const float> g, std::span<const uint16_t> cell_points, const GridShape& grid,
                           const GroundModelParams& params, std::span<uint8_t> step_cell) noexcept;
// The same over the cells of `box` only (the step cells lie there: the ground stage's box of G).
int drop_radial_fill_steps(std::span<const float> g, std::span<const uint16_t> cell_points, const GridShape& grid,
                           const CellBox& box, const GroundModelParams& params, std::span<uint8_t> step_cell) noexcept;

}  // namespace drivable::pipeline
