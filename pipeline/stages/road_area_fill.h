// The last step of the road area M2 (road_labelling.h, road_area): every cell of the grid whose centre lies within
// the reach of its azimuth bin, area[c] = lut.distance_m[c] <= reach[lut.bin[c]], computed only inside the box of
// cells that can pass (the other cells are 0 without their lookups).
#pragma once

#include <cstdint>
#include <span>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/polar.h"

namespace drivable::pipeline {

// Rows and columns of `grid` that hold every cell centre within reach[b] of the origin in a direction of azimuth bin
// b (bins of 2 pi / reach.size() from +x towards +y, as azimuth_bin). The box is conservative: it allows for the
// error of fast_atan2 (which assigned the cells to bins) and for rounding, so a cell outside it cannot pass the test
// of fill_within_reach. A reach that is not a finite number below 1e6 m gives the whole grid.
[[nodiscard]] CellBox reach_box(const GridShape& grid, std::span<const float> reach) noexcept;

// area[c] = lut.distance_m[c] <= reach[lut.bin[c]] for every cell c of `grid` (lut built for grid with
// reach.size() bins; area has grid.cells() entries), the same result as the test on every cell.
// With hole_near and hole_far (reach.size() entries each; E27, road_labelling.h), a cell whose distance d lies in
// its bin's hidden interval, hole_near[b] < d < hole_far[b], is 0 as well (an interval with far <= near is none).
void fill_within_reach(const GridShape& grid, const PolarLut& lut, std::span<const float> reach,
                       std::span<uint8_t> area, std::span<const float> hole_near = {},
                       std::span<const float> hole_far = {}) noexcept;

}  // namespace drivable::pipeline
