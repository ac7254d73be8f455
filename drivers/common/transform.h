// Mounting pose (configuration) -> rigid transform from the sensor frame into the vehicle frame.
#pragma once

#include <Eigen/Geometry>

#include "config/config.h"

namespace drivable::drivers {

// Vehicle frame x forward, y left, z up (metres); the pose's angles in degrees, applied roll about x, then
// pitch about y, then yaw about z (R = Rz(yaw) * Ry(pitch) * Rx(roll)), translation = the sensor origin.
Eigen::Isometry3f mount_to_isometry(const config::Pose& pose) noexcept;

}  // namespace drivable::drivers
