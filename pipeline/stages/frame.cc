#include <cmath>
#include <limits>

#include "pipeline/stages/overhead.h"
#include "pipeline/stages/stage.h"

namespace drivable::pipeline {

void OutputGrid::allocate(const config::GridConfig& g) {
  rows = g.rows;
  cols = g.cols;
  cell_m = static_cast<float>(g.cell_m);
  vehicle_row = g.vehicle_row;
  vehicle_col = g.vehicle_col;
  const auto n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  cls.assign(n, static_cast<uint8_t>(CellClass::kUnknown));
  height_m.assign(n, std::numeric_limits<float>::quiet_NaN());
  confidence.assign(n, 0.0f);
}

void Frame::allocate(const config::Config& config, int image_rows, int image_cols, int image_layers) {
  scan.image.allocate(image_rows, image_cols, image_layers);
  perception.allocate(config, image_rows, image_cols, image_layers);
  grid.allocate(config.grid);
}

void PerceptionBuffers::allocate(const config::Config& config, int image_rows_, int image_cols_, int image_layers) {
  (void)image_layers;  // perception reads layer 0 only
  grid = GridShape::from(config.grid);
  half_grid = grid.half();
  image_rows = image_rows_;
  image_cols = image_cols_;
  // Unknown boxes (the whole grid) are always true; a re-allocation must not keep the boxes of the old buffers.
  cell_box_known = count_box_known = ground_box_known = grid_height_box_known = false;
  fused_box_known = output_box_known = false;
  const auto pixels = static_cast<std::size_t>(image_rows) * static_cast<std::size_t>(image_cols);
  const auto cells = grid.cells();
  constexpr float kInf = std::numeric_limits<float>::infinity();

  use_levelled = false;
  level_x.assign(pixels, 0.0f);
  level_y.assign(pixels, 0.0f);
  level_z.assign(pixels, 0.0f);
  deskewed = false;
  skewed_x.assign(pixels, 0.0f);
  skewed_y.assign(pixels, 0.0f);
  skewed_z.assign(pixels, 0.0f);
  sensor_height_m = 0.0;
  sensor_tilt_deg = 0.0;
  mount = MountEstimate{};

  pixel_cell.assign(pixels, -1);
  point_label.assign(pixels, 0);
  road_pixel.assign(pixels, 0);

  cell_min_z.assign(cells, kInf);
  cell_max_z.assign(cells, -kInf);
  cell_points.assign(cells, 0);
  cell_state.assign(cells, 0);
  overhead_scratch.assign(2 * overhead_blocks(grid), 0.0f);
  ground_g.assign(cells, 0.0f);
  cell_ground_points.assign(cells, 0);
  cell_obstacle_points.assign(cells, 0);
  obstacle_cell.assign(cells, 0);
  step_cell.assign(cells, 0);
  vegetation_cell.assign(cells, 0);
  road_area.assign(cells, 0);
  reach_mask.assign(cells, 0);
  reachable.assign(cells, 0);
  previous_moved.assign(cells, 0);
  drivable.assign(cells, 0);
  drivable_probability.assign(cells, 0.0f);
}

}  // namespace drivable::pipeline
