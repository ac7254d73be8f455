// Ego motion and the sensor: the vehicle pose along the scene's trajectory, and one firing group of a spinning
// LiDAR ray-cast from the pose at its firing time, so a rotation carries the vehicle's motion during the sweep.
// Beams come from the model's calibration (elevation, azimuth offset, firing offset, Velodyne-style origin
// offsets); noise is a hash of (seed, group, laser), so a run is reproducible and independent of order.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

#include "drivers/common/sensor_model.h"
#include "tools/simcore/world.h"

namespace drivable::sim {

// Pose in the world (odometry) frame: metres and radians, rotation R = Rz(yaw) Ry(pitch) Rx(roll).
struct Pose6 {
  double x = 0, y = 0, z = 0, roll = 0, pitch = 0, yaw = 0;
  [[nodiscard]] Eigen::Isometry3d matrix() const {
    Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
    m.translate(Eigen::Vector3d(x, y, z));
    m.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
    return m;
  }
};

// Ground height for a wheel: the surface without grass blades (a tyre presses grass down).
inline double wheel_ground(const World& w, double x, double y) {
  const SurfaceSample s = w.surface(x, y);
  return s.z - s.grass_m;
}

// Vehicle pose (origin on the ground below the rear axle) `t_s` seconds after the start of the trajectory.
inline Pose6 vehicle_pose(const World& world, double t_s) {
  const Trajectory& tr = world.scene().trajectory;
  Pose6 p;
  p.yaw = tr.yaw_rad + tr.yaw_rate_rps * t_s;
  if (std::abs(tr.yaw_rate_rps) < 1e-9) {
    p.x = tr.x_m + tr.speed_mps * t_s * std::cos(tr.yaw_rad);
    p.y = tr.y_m + tr.speed_mps * t_s * std::sin(tr.yaw_rad);
  } else {  // arc of radius v / omega
    const double r = tr.speed_mps / tr.yaw_rate_rps;
    p.x = tr.x_m + r * (std::sin(p.yaw) - std::sin(tr.yaw_rad));
    p.y = tr.y_m - r * (std::cos(p.yaw) - std::cos(tr.yaw_rad));
  }
  if (tr.follow_ground) {
    const double c = std::cos(p.yaw), s = std::sin(p.yaw), ht = tr.track_m / 2, wb = tr.wheelbase_m;
    const double rl = wheel_ground(world, p.x - s * ht, p.y + c * ht);
    const double rr = wheel_ground(world, p.x + s * ht, p.y - c * ht);
    const double fl = wheel_ground(world, p.x + c * wb - s * ht, p.y + s * wb + c * ht);
    const double fr = wheel_ground(world, p.x + c * wb + s * ht, p.y + s * wb - c * ht);
    p.z = 0.5 * (rl + rr);
    p.pitch = -std::atan2(0.5 * (fl + fr) - p.z, wb);  // nose up is negative pitch about +y (left)
    p.roll = std::atan2(0.5 * (rl + fl) - 0.5 * (rr + fr), tr.track_m);  // left side up is positive roll
  } else {
    p.z = world.base_height(p.x, p.y);
  }
  const double phase = 2.0 * std::numbers::pi * t_s / tr.sway_period_s;
  p.roll += tr.sway_roll_rad * std::sin(phase);
  p.pitch += tr.sway_pitch_rad * std::sin(1.3 * phase + 0.7);  // incommensurate with roll, so they do not lock
  return p;
}

inline Pose6 mount_pose(const SensorSettings& s) {
  return {s.mount_x_m, s.mount_y_m, s.mount_z_m, s.mount_roll_rad, s.mount_pitch_rad, s.mount_yaw_rad};
}

// The returns of one firing group, indexed by laser id, plus its truth.
struct GroupSample {
  int64_t index = 0;        // global group number since the start of the capture
  int frame = 0;            // rotation the group belongs to (azimuth wraps at 360)
  float azimuth_deg = 0.0f; // raw group azimuth [0, 360)
  int64_t time_ns = 0;
  std::array<float, drivers::kMaxLasers> range_m{};       // 0 = no return
  std::array<uint8_t, drivers::kMaxLasers> intensity{};
  std::array<uint8_t, drivers::kMaxLasers> label{};       // PointLabel
  std::array<float, drivers::kMaxLasers> laser_azimuth_deg{};  // where the laser pointed [0, 360), clockwise
  std::array<Eigen::Vector3f, drivers::kMaxLasers> hit_world{};  // the return's point, world frame (range > 0)
  Eigen::Vector3f sensor_world = Eigen::Vector3f::Zero();        // sensor origin at the group's time
};

struct SweepOptions {
  double rpm = 600.0;
  int64_t start_time_ns = 1'700'000'000'000'000'000;  // capture start, ns since the epoch (2023-11-14)
  Pose6 mount;                                        // sensor in the vehicle frame
  double range_sigma_m = 0.01;
  double dropout = 0.0;
  double spurious_rate = 0.0;
  uint64_t seed = 1;
  double min_range_m = 0.3;
};

class SensorSweep {
 public:
  SensorSweep(const World& world, const drivers::SensorModel& model, const drivers::Calibration& calibration,
              const SweepOptions& options)
      : world_(world), model_(model), options_(options), mount_(options.mount.matrix()) {
    lasers_ = calibration.lasers;
    for (int i = 0; i < lasers_; ++i) {
      const auto& l = calibration.laser[static_cast<std::size_t>(i)];
      Beam& b = beams_[static_cast<std::size_t>(i)];
      const double e = l.elevation_deg * std::numbers::pi / 180.0;
      b.sin_e = std::sin(e);
      b.cos_e = std::cos(e);
      b.azimuth_offset_deg = l.azimuth_offset_deg;
      b.firing_s = l.firing_offset_us * 1e-6;
      b.vert_offset_m = l.vert_offset_m;
      b.horiz_offset_m = l.horiz_offset_m;
    }
    deg_per_s_ = 360.0 * options.rpm / 60.0;
    deg_per_group_ = deg_per_s_ * model.group_period_us * 1e-6;
  }

  [[nodiscard]] double groups_per_rotation() const noexcept { return 360.0 / deg_per_group_; }
  [[nodiscard]] int lasers() const noexcept { return lasers_; }
  // First group of rotation `frame` (groups are numbered from 0 at azimuth 0; negative before it).
  [[nodiscard]] int64_t first_group(int frame) const noexcept {
    return static_cast<int64_t>(std::ceil(frame * groups_per_rotation() - 1e-9));
  }
  [[nodiscard]] int64_t group_time_ns(int64_t n) const noexcept {
    return options_.start_time_ns + static_cast<int64_t>(std::llround(static_cast<double>(n) * model_.group_period_us * 1e3));
  }
  [[nodiscard]] double time_s(int64_t time_ns) const noexcept {
    return static_cast<double>(time_ns - options_.start_time_ns) * 1e-9;
  }

  void simulate(int64_t n, GroupSample& out) const {
    out.index = n;
    const double cumulative = static_cast<double>(n) * deg_per_group_;
    out.frame = static_cast<int>(std::floor(cumulative / 360.0 + 1e-12));
    out.azimuth_deg = static_cast<float>(std::max(0.0, cumulative - 360.0 * out.frame));
    out.time_ns = group_time_ns(n);
    const Eigen::Isometry3d sensor = vehicle_pose(world_, time_s(out.time_ns)).matrix() * mount_;
    const Eigen::Matrix3d rot = sensor.linear();
    out.sensor_world = sensor.translation().cast<float>();
    for (int i = 0; i < lasers_; ++i) {
      const auto li = static_cast<std::size_t>(i);
      const Beam& b = beams_[li];
      double az = out.azimuth_deg + deg_per_s_ * b.firing_s + b.azimuth_offset_deg;
      az = std::fmod(az, 360.0);
      if (az < 0) az += 360.0;
      out.laser_azimuth_deg[li] = static_cast<float>(az);
      const double a = az * std::numbers::pi / 180.0, ca = std::cos(a), sa = std::sin(a);
      // Sensor frame x forward, y left: the head turns clockwise seen from above, so y = -sin(azimuth).
      const Eigen::Vector3d dir(b.cos_e * ca, -b.cos_e * sa, b.sin_e);
      // Velodyne origin offsets (spec 2.1, "How per-laser calibration is applied"), in the ROS frame.
      const double vo = b.vert_offset_m, ho = b.horiz_offset_m;
      const Eigen::Vector3d origin(-vo * b.sin_e * ca + ho * sa, vo * b.sin_e * sa + ho * ca, vo * b.cos_e);
      const Eigen::Vector3d o = sensor * origin, d = rot * dir;
      const uint64_t key = mix64(options_.seed ^ mix64(static_cast<uint64_t>(n) * 131 + static_cast<uint64_t>(i)));
      const double u_drop = unit_from_hash(key), u_spur = unit_from_hash(mix64(key + 1));
      double range = 0.0;
      PointLabel label = PointLabel::kNone;
      if (u_spur < options_.spurious_rate) {
        range = options_.min_range_m + 0.5 + 6.0 * unit_from_hash(mix64(key + 2));
        label = PointLabel::kNoise;
      } else if (u_drop >= options_.dropout) {
        // Lead-in groups (frame -1) see the scene of frame 0.
        const RayHit hit = world_.cast(o, d, options_.min_range_m, model_.max_range_m, std::max(0, out.frame));
        if (hit.hit) {
          range = hit.t + options_.range_sigma_m * gaussian(mix64(key + 3));
          label = hit.label;
          if (range < options_.min_range_m || range > model_.max_range_m) {
            range = 0.0;
            label = PointLabel::kNone;
          }
        }
      }
      out.range_m[li] = static_cast<float>(range);
      const Eigen::Vector3d hit = o + range * d;
      out.hit_world[li] = hit.cast<float>();
      out.label[li] = static_cast<uint8_t>(label);
      out.intensity[li] = range > 0 ? intensity_of(label, key) : 0;
    }
  }

 private:
  struct Beam {
    double sin_e = 0, cos_e = 1, azimuth_offset_deg = 0, firing_s = 0, vert_offset_m = 0, horiz_offset_m = 0;
  };

  // Standard normal from one hash (Box-Muller on two 26-bit halves).
  static double gaussian(uint64_t h) noexcept {
    const double u1 = (static_cast<double>(h >> 38) + 1.0) / 67108865.0;
    const double u2 = static_cast<double>((h >> 12) & 0x3FFFFFF) / 67108864.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

  // Plausible reflectivity per material (asphalt dark, concrete and metal brighter), +-8 of jitter.
  static uint8_t intensity_of(PointLabel l, uint64_t key) noexcept {
    int base = 40;
    switch (l) {
      case PointLabel::kGroundRoad: base = 22; break;
      case PointLabel::kGroundOther: base = 45; break;
      case PointLabel::kObstacle: base = 90; break;
      case PointLabel::kNegativeObstacle: base = 15; break;
      case PointLabel::kVegetation: base = 60; break;
      case PointLabel::kNoise: base = 5; break;
      case PointLabel::kNone: break;
    }
    return static_cast<uint8_t>(std::clamp(base + static_cast<int>(mix64(key + 4) % 17) - 8, 1, 255));
  }

  const World& world_;
  const drivers::SensorModel& model_;
  SweepOptions options_;
  Eigen::Isometry3d mount_;
  int lasers_ = 0;
  std::array<Beam, drivers::kMaxLasers> beams_{};
  double deg_per_s_ = 0.0;
  double deg_per_group_ = 0.0;
};

}  // namespace drivable::sim
