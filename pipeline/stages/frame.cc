#include <cmath>
#include <limits>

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

void PerceptionBuffers::allocate(const config::Config& config, int image_rows, int image_cols, int image_layers) {
  (void)config;
  (void)image_rows;
  (void)image_cols;
  (void)image_layers;
}

}  // namespace drivable::pipeline
