// Limits a decoder's integer-azimuth arithmetic and centidegree trig table are sized for. A calibration from a
// file or a caller may hold anything; clamping it once at construction keeps the per-packet loop in range.
#pragma once

#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

// Per laser: elevation to [-90, 90] degrees, azimuth offset to [-180, 180] degrees, firing offset to
// [0, 1000] microseconds; optical_centre_offset_m to [-1, 1] metres. Non-finite values become 0.
void clamp_calibration(Calibration& calibration) noexcept;

}  // namespace drivable::drivers
