// drivable-sim --kitti-out: the rendered rotations of a simulator output folder as SemanticKITTI-format frames
// (docs/simulator.md, "KITTI-format frames"):
//   velodyne/NNNNNN.bin  float32 x, y, z, reflectance per return, SENSOR frame (x forward, y left, z up, metres),
//                        one rotation in firing order (group by group, lasers by firing time within a group);
//   labels/NNNNNN.label  uint32 per point, SemanticKITTI semantic id in the low 16 bits, instance 0;
//   poses.txt            KITTI odometry camera poses (3x4 per line) such that Tr^-1 * P * Tr is the vehicle pose
//                        of poses.csv (odometry frame), Tr from calib.txt;
//   calib.txt            Tr (velodyne -> camera, KITTI axes) and placeholder P0..P3; times.txt (s per scan).
// Built from the truth files the capture wrote (laser, azimuth, range before quantisation, label), so the points
// are exactly the returns the packets carry. Setup-style code: throws std::runtime_error on I/O errors.
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "drivers/common/sensor_model.h"
#include "tools/simcore/kitti.h"
#include "tools/simcore/sensor_sim.h"
#include "tools/simcore/truth.h"
#include "tools/simcore/world.h"

namespace drivable::sim {

// SemanticKITTI semantic ids (semantic-kitti.yaml of the SemanticKITTI API, "labels").
namespace kitti_class {
inline constexpr uint16_t kOutlier = 1;
inline constexpr uint16_t kCar = 10;
inline constexpr uint16_t kPerson = 30;
inline constexpr uint16_t kRoad = 40;
inline constexpr uint16_t kSidewalk = 48;
inline constexpr uint16_t kBuilding = 50;
inline constexpr uint16_t kFence = 51;
inline constexpr uint16_t kOtherStructure = 52;
inline constexpr uint16_t kVegetation = 70;
inline constexpr uint16_t kTrunk = 71;
inline constexpr uint16_t kTerrain = 72;
inline constexpr uint16_t kPole = 80;
inline constexpr uint16_t kOtherObject = 99;
}  // namespace kitti_class

// KITTI's velodyne -> camera transform: camera axes x right, y down, z forward; the camera 0.27 m ahead of and
// 0.08 m below the scanner (approximate geometry of the KITTI car, Geiger et al. 2013, "Vision meets Robotics").
inline Eigen::Isometry3d kitti_velo_to_cam() {
  Eigen::Matrix4d m;
  m << 0, -1, 0, 0,  //
      0, 0, -1, -0.08, //
      1, 0, 0, -0.27,  //
      0, 0, 0, 1;
  Eigen::Isometry3d t;
  t.matrix() = m;
  return t;
}

// Class of an obstacle from its scene name (`type#index` unless the scene names it). Names the simulator cannot
// place in a SemanticKITTI class are other-object.
inline uint16_t kitti_obstacle_class(std::string_view name) {
  struct Word {
    std::string_view word;
    uint16_t id;
  };
  static constexpr Word kWords[] = {
      {"car", kitti_class::kCar},          {"pedestrian", kitti_class::kPerson}, {"person", kitti_class::kPerson},
      {"people", kitti_class::kPerson},    {"pole", kitti_class::kPole},         {"wall", kitti_class::kBuilding},
      {"barrier", kitti_class::kFence},    {"fence", kitti_class::kFence},       {"trunk", kitti_class::kTrunk},
      {"tree", kitti_class::kTrunk},       {"gantry", kitti_class::kOtherStructure},
      {"rack", kitti_class::kOtherStructure},
  };
  for (const Word& w : kWords) {
    if (name.find(w.word) != std::string_view::npos) return w.id;
  }
  return kitti_class::kOtherObject;
}

// Distance (metres) from a world point to one scene shape, 0 inside. The solid's vertical extent is taken from the
// ground under its centre (the world rests it on the lowest ground under the footprint; close enough to tell
// shapes apart).
inline double shape_distance(const World& world, const Shape& s, const Eigen::Vector3d& p) {
  const double dx = p.x() - s.centre.x, dy = p.y() - s.centre.y;
  double out_xy = 0.0;
  if (s.kind == ShapeKind::kCylinder) {
    out_xy = std::max(0.0, std::hypot(dx, dy) - s.radius_m);
  } else {
    const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
    const double lx = c * dx + sn * dy, ly = -sn * dx + c * dy;
    out_xy = std::hypot(std::max(0.0, std::abs(lx) - s.length_m / 2), std::max(0.0, std::abs(ly) - s.width_m / 2));
  }
  const double ground = world.surface(s.centre.x, s.centre.y).z;
  const double z0 = ground + s.bottom_m - 0.05, z1 = ground + s.bottom_m + s.height_m;
  const double out_z = p.z() < z0 ? z0 - p.z() : p.z() > z1 ? p.z() - z1 : 0.0;
  return std::hypot(out_xy, out_z);
}

// SemanticKITTI id of a simulated return at `world_point` (world frame) in rotation `frame`.
// Choices (docs/simulator.md): ground-other is sidewalk on raised areas and their curbs, terrain elsewhere;
// a hole is other-structure (SemanticKITTI has no class for it; it must stay non-ground); a spurious echo is
// outlier (ignored by drivable-eval, where the simulator's own labels score it as non-ground).
inline uint16_t kitti_class_of(PointLabel label, const World& world, const Eigen::Vector3d& world_point, int frame) {
  switch (label) {
    case PointLabel::kGroundRoad: return kitti_class::kRoad;
    case PointLabel::kGroundOther: {
      // A curb face lies on the raised area's edge: look a few centimetres around the point.
      constexpr double kProbeM = 0.03;
      constexpr std::array<std::array<double, 2>, 5> kProbes = {
          {{0, 0}, {kProbeM, 0}, {-kProbeM, 0}, {0, kProbeM}, {0, -kProbeM}}};
      for (const auto& d : kProbes) {
        if (world.surface(world_point.x() + d[0], world_point.y() + d[1]).kind == SurfaceKind::kRaised)
          return kitti_class::kSidewalk;
      }
      return kitti_class::kTerrain;
    }
    case PointLabel::kObstacle: {
      const Shape* best = nullptr;
      double best_d = 0.25;  // metres: farther than this from every shape, the type is unknown
      for (const Shape& s : world.scene().shapes) {
        if (frame < s.first_frame || frame > s.last_frame) continue;
        const double d = shape_distance(world, s, world_point);
        if (d < best_d) {
          best_d = d;
          best = &s;
        }
      }
      return best != nullptr ? kitti_obstacle_class(best->name) : kitti_class::kOtherObject;
    }
    case PointLabel::kNegativeObstacle: return kitti_class::kOtherStructure;
    case PointLabel::kNoise: return kitti_class::kOutlier;
    case PointLabel::kVegetation: return kitti_class::kVegetation;
    case PointLabel::kNone: break;
  }
  return 0;
}

// Sensor-frame point of a return: the simulator's beam model (tools/simcore/sensor_sim.h: direction from elevation
// and clockwise azimuth, Velodyne origin offsets of spec section 2.1) at the truth range.
inline Eigen::Vector3d sensor_point(const drivers::LaserCalibration& l, double azimuth_deg, double range_m) {
  const double e = l.elevation_deg * std::numbers::pi / 180.0, a = azimuth_deg * std::numbers::pi / 180.0;
  const double se = std::sin(e), ce = std::cos(e), sa = std::sin(a), ca = std::cos(a);
  const double vo = l.vert_offset_m, ho = l.horiz_offset_m;
  const Eigen::Vector3d origin(-vo * se * ca + ho * sa, vo * se * sa + ho * ca, vo * ce);
  return origin + range_m * Eigen::Vector3d(ce * ca, -ce * sa, se);
}

// Nominal reflectance (0..1) per material, the simulator's intensity bases / 255 without the jitter (the packets'
// intensities are not in the truth files; the pipeline does not use them).
inline float kitti_reflectance_of(PointLabel label) {
  switch (label) {
    case PointLabel::kGroundRoad: return 22.0f / 255.0f;
    case PointLabel::kGroundOther: return 45.0f / 255.0f;
    case PointLabel::kObstacle: return 90.0f / 255.0f;
    case PointLabel::kNegativeObstacle: return 15.0f / 255.0f;
    case PointLabel::kVegetation: return 60.0f / 255.0f;
    case PointLabel::kNoise: return 5.0f / 255.0f;
    case PointLabel::kNone: break;
  }
  return 0.0f;
}

// "x,y,z,roll,pitch,yaw" (metres, degrees), as drivable-eval --mount reads it.
inline std::string kitti_mount_text(const Pose6& m) {
  const double k = 180.0 / std::numbers::pi;
  char text[160];
  std::snprintf(text, sizeof text, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g", m.x, m.y, m.z, m.roll * k, m.pitch * k, m.yaw * k);
  return text;
}

struct KittiExportSummary {
  int frames = 0;
  uint64_t points = 0;
};

// Writes kitti_dir from the truth files and poses.csv of sim_dir (write_capture's output for the same world,
// calibration and sweep options).
inline KittiExportSummary write_kitti_frames(const World& world, const drivers::SensorModel& model,
                                             const drivers::Calibration& calibration, const SweepOptions& sweep_options,
                                             const std::string& sim_dir, const std::string& kitti_dir) {
  namespace fs = std::filesystem;
  const fs::path root(kitti_dir);
  fs::create_directories(root / "velodyne");
  fs::create_directories(root / "labels");
  std::vector<PoseRow> poses;
  std::string err;
  if (!read_poses_csv(sim_dir + "/poses.csv", poses, err)) throw std::runtime_error(err);

  const SensorSweep sweep(world, model, calibration, sweep_options);
  const Eigen::Isometry3d mount = sweep_options.mount.matrix();
  // Lasers of a group in the order they fire (firing offset, then id).
  std::vector<int> fire_rank(static_cast<std::size_t>(calibration.lasers));
  {
    std::vector<int> order(static_cast<std::size_t>(calibration.lasers));
    for (int i = 0; i < calibration.lasers; ++i) order[static_cast<std::size_t>(i)] = i;
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
      return calibration.laser[static_cast<std::size_t>(a)].firing_offset_us <
             calibration.laser[static_cast<std::size_t>(b)].firing_offset_us;
    });
    for (std::size_t r = 0; r < order.size(); ++r) fire_rank[static_cast<std::size_t>(order[r])] = static_cast<int>(r);
  }

  const Eigen::Isometry3d tr = kitti_velo_to_cam(), tr_inv = tr.inverse();
  std::ofstream pose_file((root / "poses.txt").string()), times((root / "times.txt").string());
  KittiExportSummary sum;
  std::vector<TruthPoint> truth;
  std::vector<KittiPoint> points;
  std::vector<uint32_t> labels;
  char name[32];
  for (int f = 0; f < static_cast<int>(poses.size()); ++f) {
    if (!read_points(scan_file(sim_dir, "points", f), truth, err)) throw std::runtime_error(err);
    std::stable_sort(truth.begin(), truth.end(), [&](const TruthPoint& a, const TruthPoint& b) {
      if (a.group != b.group) return a.group < b.group;
      return fire_rank[a.laser] < fire_rank[b.laser];
    });
    points.clear();
    labels.clear();
    const int64_t first = sweep.first_group(f);
    uint32_t pose_group = UINT32_MAX;
    Eigen::Isometry3d sensor_to_world = Eigen::Isometry3d::Identity();
    for (const TruthPoint& t : truth) {
      if (t.laser >= calibration.lasers) throw std::runtime_error(scan_file(sim_dir, "points", f) + ": bad laser id");
      if (t.group != pose_group) {  // the sensor's pose when this group fired
        pose_group = t.group;
        const double ts = sweep.time_s(sweep.group_time_ns(first + t.group));
        sensor_to_world = vehicle_pose(world, ts).matrix() * mount;
      }
      const Eigen::Vector3d p = sensor_point(calibration.laser[t.laser], t.azimuth_deg, t.range_m);
      const auto label = static_cast<PointLabel>(t.label);
      points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                        kitti_reflectance_of(label)});
      labels.push_back(kitti_class_of(label, world, sensor_to_world * p, f));
    }
    std::snprintf(name, sizeof name, "%06d", f);
    write_kitti_bin((root / "velodyne" / (std::string(name) + ".bin")).string(), points);
    write_kitti_label((root / "labels" / (std::string(name) + ".label")).string(), labels);
    pose_file << kitti_pose_line(tr * poses[static_cast<std::size_t>(f)].pose.matrix() * tr_inv);
    std::snprintf(name, sizeof name, "%.6e\n",
                  static_cast<double>(poses[static_cast<std::size_t>(f)].time_ns - poses.front().time_ns) * 1e-9);
    times << name;
    sum.points += points.size();
    ++sum.frames;
  }
  if (!pose_file) throw std::runtime_error(kitti_dir + "/poses.txt: write failed");
  if (!times) throw std::runtime_error(kitti_dir + "/times.txt: write failed");

  std::ofstream calib((root / "calib.txt").string());
  // No cameras are simulated: P0..P3 are [I | 0] placeholders so KITTI readers that expect them parse the file.
  for (int i = 0; i < 4; ++i) calib << "P" << i << ": " << kitti_pose_line(Eigen::Isometry3d::Identity());
  calib << "Tr: " << kitti_pose_line(tr);
  if (!calib) throw std::runtime_error(kitti_dir + "/calib.txt: write failed");

  std::ofstream readme((root / "README").string());
  readme << "SemanticKITTI-format frames written by drivable-sim --kitti-out from " << sim_dir << " ("
         << model.id << ", " << sum.frames << " rotations); format and label choices: docs/simulator.md,\n"
         << "section \"KITTI-format frames\". Evaluate from this folder with:\n"
         << "  drivable-eval --kitti-bin velodyne/*.bin --kitti-label labels/*.label --sensor " << model.id
         << " --poses poses.txt --kitti-calib calib.txt [--mount " << kitti_mount_text(sweep_options.mount)
         << "]\n(the mount is the sensor pose on the vehicle the frames were rendered with; without it the pipeline "
            "estimates it)\n";
  if (!readme) throw std::runtime_error(kitti_dir + "/README: write failed");
  return sum;
}

}  // namespace drivable::sim
