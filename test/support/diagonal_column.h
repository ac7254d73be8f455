// Test helper for the road-area walks (road_area with a RoadGradeWalk): one range-map column pointing at 45 degrees
// (x = y = d / sqrt 2, metres, sensor frame) laid out as road_area reads it, and how far along that line the area
// it drew goes. Shared by road_field_test.cc and road_vegetation_walk_test.cc.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "pipeline/stages/perception_buffers.h"
#include "pipeline/stages/road_labelling.h"

namespace drivable::test {

struct ColumnReturn {
  float d, z;  // horizontal distance along the column (metres), height
  uint8_t road, vegetation;
  uint8_t label = static_cast<uint8_t>(pipeline::PointLabel::kGround);
};

// The column's points, one row each in the order given, with its road flags and labels; `vegetation` is per cell
// of `grid`, each return's class in the cell it falls in.
struct DiagonalColumn {
  std::vector<float> x, y, z, r;
  std::vector<uint8_t> road, label, vegetation;

  DiagonalColumn(const std::vector<ColumnReturn>& column, const pipeline::GridShape& grid)
      : vegetation(grid.cells(), 0) {
    for (const ColumnReturn& p : column) {
      x.push_back(p.d * std::sqrt(0.5f));
      y.push_back(p.d * std::sqrt(0.5f));
      z.push_back(p.z);
      r.push_back(p.d);
      road.push_back(p.road);
      label.push_back(p.label);
      vegetation[static_cast<std::size_t>(grid.cell_of(x.back(), y.back()))] = p.vegetation;
    }
  }
  [[nodiscard]] pipeline::PointsView view() const { return pipeline::PointsView{x, y, z, r}; }
  [[nodiscard]] int rows() const { return static_cast<int>(r.size()); }
};

// What road_area with a RoadGradeWalk draws on: a square grid of 0.2 m cells (`cells` a side) with the sensor at
// its centre, the polar table of 10-degree bins, the walk's scratch and the area, step and obstacle layers (no
// steps, no obstacles until a test sets some).
struct WalkGrid {
  pipeline::GridShape grid;
  pipeline::PolarLut lut;
  std::vector<float> scratch = std::vector<float>(72);
  std::vector<uint8_t> area, step, obstacle;

  explicit WalkGrid(int cells) : WalkGrid(pipeline::GridShape{cells, cells, 0.2f, cells / 2, cells / 2}) {}
  explicit WalkGrid(const pipeline::GridShape& shape)
      : grid(shape), area(grid.cells()), step(grid.cells(), 0), obstacle(grid.cells(), 0) {
    lut.build(grid, 36);
  }
};

// The farthest distance, in 0.1 m steps from 0.1 m to below `max_d`, whose cell on the 45-degree line is in `area`;
// 0 when none is.
inline float diagonal_reach(const std::vector<uint8_t>& area, const pipeline::GridShape& grid, float max_d) {
  float far = 0.0f;
  for (float d = 0.1f; d < max_d; d += 0.1f) {
    if (area[static_cast<std::size_t>(grid.cell_of(d * std::sqrt(0.5f), d * std::sqrt(0.5f)))]) far = d;
  }
  return far;
}

}  // namespace drivable::test
