#include "drivers/common/angle_table.h"

#include <cmath>
#include <numbers>

namespace drivable::drivers {
namespace {

std::array<CentidegreeTrig, kCentidegreesPerTurn> make_table() {
  std::array<CentidegreeTrig, kCentidegreesPerTurn> table{};
  for (std::size_t i = 0; i < table.size(); ++i) {
    const double rad = static_cast<double>(i) * 0.01 * std::numbers::pi / 180.0;
    table[i] = CentidegreeTrig{static_cast<float>(std::cos(rad)), static_cast<float>(std::sin(rad))};
  }
  return table;
}

}  // namespace

const std::array<CentidegreeTrig, kCentidegreesPerTurn>& centidegree_trig_table() {
  static const std::array<CentidegreeTrig, kCentidegreesPerTurn> table = make_table();
  return table;
}

void LaserAngleTerms::set(const Calibration& calibration) noexcept {
  for (std::size_t i = 0; i < calibration.laser.size(); ++i) {
    const LaserCalibration& laser = calibration.laser[i];
    const double elevation = laser.elevation_deg * std::numbers::pi / 180.0;
    cos_elevation[i] = static_cast<float>(std::cos(elevation));
    sin_elevation[i] = static_cast<float>(std::sin(elevation));
    azimuth_offset_centi[i] = static_cast<int32_t>(std::lround(laser.azimuth_offset_deg * 100.0f));
  }
}

}  // namespace drivable::drivers
