// Writes a decoded drivable grid as a PNG (libpng): one square of `scale` pixels per cell, forward (x) up and
// left (y) to the left as seen from above, the vehicle cell marked, and a legend of the classes below the grid.
#pragma once

#include <string>

#include "pipeline/output/grid_receiver.h"

namespace drivable::tools {

// Returns an error message, empty on success.
std::string write_grid_png(const pipeline::output::GridFrame& frame, const std::string& path, int scale);

}  // namespace drivable::tools
