// Hand-built sensor models for the simulator tests, so they do not depend on the drivers' registry.
// VLP-16 facts from ../shared/specs/lidar-packets.md section 2.2 (elevation table, 2.304 us laser slot,
// 55.296 us per firing sequence, 2 mm LSB).
#pragma once

#include "drivers/common/sensor_model.h"

namespace drivable::sim::test {

inline drivers::SensorModel vlp16_like() {
  drivers::SensorModel m;
  m.id = "vlp16";
  m.description = "VLP-16 (test copy)";
  m.lasers = 16;
  m.groups_per_packet = 24;
  m.group_period_us = 55.296;
  m.distance_unit_m = 0.002;
  m.max_range_m = 100.0;
  constexpr float kElev[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
  m.nominal.lasers = 16;
  for (int i = 0; i < 16; ++i) {
    m.nominal.laser[static_cast<std::size_t>(i)].elevation_deg = kElev[i];
    m.nominal.laser[static_cast<std::size_t>(i)].firing_offset_us = 2.304f * static_cast<float>(i);
  }
  return m;
}

}  // namespace drivable::sim::test
