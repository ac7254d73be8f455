#include "drivers/common/sensor_model.h"

#include <algorithm>
#include <cmath>

namespace drivable::drivers {

int SensorModel::columns_at(double rpm) const noexcept {
  if (!(group_period_us > 0.0)) return 1;
  // The supported spin range; NaN falls to the lower bound.
  const double clamped = std::isnan(rpm) ? 300.0 : std::clamp(rpm, 300.0, 1200.0);
  const double rotation_us = 60e6 / clamped;
  return std::max(1, static_cast<int>(std::lround(rotation_us / group_period_us)));
}

}  // namespace drivable::drivers
