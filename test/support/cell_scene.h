// Test helper: the inputs of the ground stage's point passes (ground_model.h, ground_refine.h) for a rows x cols
// grid: the points (x, y, z, range), each point's cell (or -1 for none), the Max-Min statistics and classes of the
// cells, and the reference matrix G. The tests fill it; this only holds it and views it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "pipeline/stages/elevation_map.h"

namespace drivable::test {

struct CellScene {
  int rows = 0, cols = 0;
  std::vector<float> x, y, z, range;
  std::vector<int32_t> pixel_cell;
  std::vector<uint8_t> state;
  std::vector<float> min_z, max_z, g;

  [[nodiscard]] pipeline::PointsView view() const { return pipeline::PointsView{x, y, z, range}; }
  [[nodiscard]] std::size_t cells() const { return static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols); }
};

}  // namespace drivable::test
