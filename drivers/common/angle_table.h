// Trigonometry the centidegree family loops (RoboSense, Leishen) need per return: cos/sin of every whole 0.01
// degree of azimuth, and each laser's elevation terms and azimuth offset. Both are built at setup (the table once
// per process, the laser terms when a calibration arrives); afterwards a lookup is an indexed load (hot-path safe).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

inline constexpr std::size_t kCentidegreesPerTurn = 36000;

struct CentidegreeTrig {
  float cos = 1.0f;
  float sin = 0.0f;
};

// Entry i holds cos/sin of i * 0.01 degrees, i in [0, 36000).
const std::array<CentidegreeTrig, kCentidegreesPerTurn>& centidegree_trig_table();

// Indexed by laser id; lasers past calibration.lasers keep whatever the calibration holds for them.
struct LaserAngleTerms {
  std::array<float, kMaxLasers> cos_elevation{};
  std::array<float, kMaxLasers> sin_elevation{};
  std::array<int32_t, kMaxLasers> azimuth_offset_centi{};  // azimuth_offset_deg in whole 0.01 degrees, rounded

  void set(const Calibration& calibration) noexcept;
};

}  // namespace drivable::drivers
