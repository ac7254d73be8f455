// Outputs of the perception stages that travel with a frame (owned by pipeline/stages).
#pragma once

#include "config/config.h"

namespace drivable::pipeline {

struct PerceptionBuffers {
  // Sizes every buffer once at start-up from the grid geometry and the range-image size.
  void allocate(const config::Config& config, int image_rows, int image_cols, int image_layers);
};

}  // namespace drivable::pipeline
