#include "drivers/common/calibration_limits.h"

#include <algorithm>
#include <cmath>

namespace drivable::drivers {

void clamp_calibration(Calibration& calibration) noexcept {
  auto clean = [](float v, float lo, float hi) { return std::isfinite(v) ? std::clamp(v, lo, hi) : 0.0f; };
  for (LaserCalibration& l : calibration.laser) {
    l.elevation_deg = clean(l.elevation_deg, -90.0f, 90.0f);
    l.azimuth_offset_deg = clean(l.azimuth_offset_deg, -180.0f, 180.0f);
    l.firing_offset_us = clean(l.firing_offset_us, 0.0f, 1000.0f);
  }
  calibration.optical_centre_offset_m = clean(calibration.optical_centre_offset_m, -1.0f, 1.0f);
}

}  // namespace drivable::drivers
