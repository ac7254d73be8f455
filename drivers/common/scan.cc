#include "drivers/common/scan.h"

#include <algorithm>

namespace drivable::drivers {

void RangeImage::allocate(int rows_, int cols_, int layers_) {
  rows = rows_;
  cols = cols_;
  layers = layers_;
  const auto n = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) * static_cast<std::size_t>(layers);
  range_m.assign(n, 0.0f);
  x.assign(n, 0.0f);
  y.assign(n, 0.0f);
  z.assign(n, 0.0f);
  azimuth_deg.assign(n, 0.0f);
  time_offset_ns.assign(n, 0);
  intensity.assign(n, 0);
  return_index.assign(n, 0);
  row_elevation_deg.assign(static_cast<std::size_t>(rows), 0.0f);
  row_laser.assign(static_cast<std::size_t>(rows), 0);
}

void RangeImage::clear() noexcept { std::fill(range_m.begin(), range_m.end(), 0.0f); }

}  // namespace drivable::drivers
