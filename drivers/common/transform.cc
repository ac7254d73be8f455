#include "drivers/common/transform.h"

#include <numbers>

namespace drivable::drivers {

Eigen::Isometry3f mount_to_isometry(const config::Pose& pose) noexcept {
  constexpr double kDegToRad = std::numbers::pi / 180.0;
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(pose.yaw_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pose.pitch_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pose.roll_deg * kDegToRad, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = Eigen::Vector3d(pose.x_m, pose.y_m, pose.z_m);
  return t.cast<float>();
}

}  // namespace drivable::drivers
