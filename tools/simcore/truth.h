// Ground truth of a simulated capture: per-point labels, the bird's-eye truth grid per scan in the daemon's grid
// geometry, the pose file, and their on-disk layout (docs/simulator.md, "Output folder"). All binary files are
// little-endian with a 16-byte header; writers throw on I/O errors (setup code), readers return an error text.
#pragma once

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "config/config.h"
#include "pipeline/stages/stage.h"
#include "tools/simcore/file_reading.h"
#include "tools/simcore/sensor_sim.h"
#include "tools/simcore/world.h"

namespace drivable::sim {

// One return of a scan as the simulator produced it. 16 bytes on disk.
struct TruthPoint {
  uint32_t group = 0;         // group number within the scan (0 = first group of the rotation)
  uint16_t laser = 0;         // laser id (position in the firing group)
  uint8_t label = 0;          // PointLabel
  uint8_t reserved = 0;
  float azimuth_deg = 0.0f;   // where the laser pointed, sensor frame, clockwise [0, 360)
  float range_m = 0.0f;       // range handed to the encoder (noise included, before quantisation)
};
static_assert(sizeof(TruthPoint) == 16);

inline constexpr char kPointsMagic[4] = {'D', 'S', 'P', 'T'};
inline constexpr char kGridMagic[4] = {'D', 'S', 'G', 'T'};
inline constexpr uint32_t kTruthVersion = 1;

inline std::string scan_file(const std::string& dir, const char* stem, int scan) {
  char name[64];
  std::snprintf(name, sizeof name, "/truth/%s_%06d.bin", stem, scan);
  return dir + name;
}

namespace truth_detail {
inline void put_u32(std::ofstream& o, uint32_t v) { o.write(reinterpret_cast<const char*>(&v), 4); }
inline uint32_t get_u32(const std::vector<char>& b, std::size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}
inline bool read_all(const std::string& path, std::vector<char>& out, std::string& error) {
  std::ifstream in;
  std::streamoff size = 0;
  if (!open_binary(path, in, size, error)) return false;
  out.resize(size > 0 ? static_cast<std::size_t>(size) : 0);
  if (size > 0 && !in.read(out.data(), size)) {
    error = path + ": read failed";
    return false;
  }
  return true;
}
}  // namespace truth_detail

// points file: magic "DSPT", u32 version, u32 count, u32 lasers, then count TruthPoint records.
inline void write_points(const std::string& path, const std::vector<TruthPoint>& points, int lasers) {
  std::ofstream o(path, std::ios::binary);
  o.write(kPointsMagic, 4);
  truth_detail::put_u32(o, kTruthVersion);
  truth_detail::put_u32(o, static_cast<uint32_t>(points.size()));
  truth_detail::put_u32(o, static_cast<uint32_t>(lasers));
  o.write(reinterpret_cast<const char*>(points.data()), static_cast<std::streamsize>(points.size() * sizeof(TruthPoint)));
  if (!o) throw std::runtime_error(path + ": write failed");
}

inline bool read_points(const std::string& path, std::vector<TruthPoint>& points, std::string& error) {
  std::vector<char> b;
  if (!truth_detail::read_all(path, b, error)) return false;
  if (b.size() < 16 || std::memcmp(b.data(), kPointsMagic, 4) != 0 || truth_detail::get_u32(b, 4) != kTruthVersion) {
    error = path + ": not a truth points file of version 1";
    return false;
  }
  const uint32_t n = truth_detail::get_u32(b, 8);
  if (b.size() != 16 + std::size_t{n} * sizeof(TruthPoint)) {
    error = path + ": size does not match the record count";
    return false;
  }
  points.resize(n);
  std::memcpy(points.data(), b.data() + 16, std::size_t{n} * sizeof(TruthPoint));
  return true;
}

// A truth grid in the daemon's grid geometry (OutputGrid semantics); cls holds pipeline::CellClass values.
struct TruthGrid {
  int rows = 0, cols = 0;
  float cell_m = 0.0f;
  int vehicle_row = 0, vehicle_col = 0;
  std::vector<uint8_t> cls;
};

// grid file: magic "DSGT", u32 version, u16 rows, u16 cols, f32 cell_m, u16 vehicle_row, u16 vehicle_col,
// then rows*cols bytes of CellClass, row-major (row along x forward, column along y left).
inline void write_grid(const std::string& path, const TruthGrid& g) {
  std::ofstream o(path, std::ios::binary);
  o.write(kGridMagic, 4);
  truth_detail::put_u32(o, kTruthVersion);
  const uint16_t dims[2] = {static_cast<uint16_t>(g.rows), static_cast<uint16_t>(g.cols)};
  o.write(reinterpret_cast<const char*>(dims), 4);
  o.write(reinterpret_cast<const char*>(&g.cell_m), 4);
  const uint16_t veh[2] = {static_cast<uint16_t>(g.vehicle_row), static_cast<uint16_t>(g.vehicle_col)};
  o.write(reinterpret_cast<const char*>(veh), 4);
  o.write(reinterpret_cast<const char*>(g.cls.data()), static_cast<std::streamsize>(g.cls.size()));
  if (!o) throw std::runtime_error(path + ": write failed");
}

inline bool read_grid(const std::string& path, TruthGrid& g, std::string& error) {
  std::vector<char> b;
  if (!truth_detail::read_all(path, b, error)) return false;
  if (b.size() < 20 || std::memcmp(b.data(), kGridMagic, 4) != 0 || truth_detail::get_u32(b, 4) != kTruthVersion) {
    error = path + ": not a truth grid file of version 1";
    return false;
  }
  uint16_t dims[2], veh[2];
  std::memcpy(dims, b.data() + 8, 4);
  std::memcpy(&g.cell_m, b.data() + 12, 4);
  std::memcpy(veh, b.data() + 16, 4);
  g.rows = dims[0];
  g.cols = dims[1];
  g.vehicle_row = veh[0];
  g.vehicle_col = veh[1];
  if (b.size() != 20 + std::size_t{dims[0]} * dims[1]) {
    error = path + ": size does not match rows x cols";
    return false;
  }
  g.cls.assign(b.begin() + 20, b.end());
  return true;
}

// poses.csv: header line, then time_ns,x,y,z,roll,pitch,yaw per scan (vehicle pose, odometry frame, m / rad).
struct PoseRow {
  int64_t time_ns = 0;
  Pose6 pose;
};

inline std::string pose_csv_line(const PoseRow& r) {
  char line[256];
  std::snprintf(line, sizeof line, "%lld,%.6f,%.6f,%.6f,%.8f,%.8f,%.8f\n", static_cast<long long>(r.time_ns), r.pose.x,
                r.pose.y, r.pose.z, r.pose.roll, r.pose.pitch, r.pose.yaw);
  return line;
}

inline bool read_poses_csv(const std::string& path, std::vector<PoseRow>& rows, std::string& error) {
  return read_text_lines(path, error, [&rows](const std::string& line) -> std::string {
    if (line.empty() || line.rfind("time_ns", 0) == 0) return {};
    PoseRow r;
    long long t = 0;
    if (std::sscanf(line.c_str(), "%lld,%lf,%lf,%lf,%lf,%lf,%lf", &t, &r.pose.x, &r.pose.y, &r.pose.z, &r.pose.roll,
                    &r.pose.pitch, &r.pose.yaw) != 7) {
      return "expected time_ns,x,y,z,roll,pitch,yaw";
    }
    r.time_ns = t;
    rows.push_back(r);
    return {};
  });
}

// A return of the scan as the truth grid uses it: world frame, with the sensor position of its firing group.
struct Observation {
  uint32_t group = 0;
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  Eigen::Vector3f sensor = Eigen::Vector3f::Zero();
  uint8_t label = 0;  // PointLabel
};

inline void add_observations(const GroupSample& g, int lasers, uint32_t group, std::vector<Observation>& out) {
  for (int l = 0; l < lasers; ++l) {
    const auto li = static_cast<std::size_t>(l);
    if (g.range_m[li] > 0.0f) out.push_back({group, g.hit_world[li], g.sensor_world, g.label[li]});
  }
}

// Longest gap between two consecutive ground returns of one firing group across which the ground between
// them counts as observed (docs/simulator.md, "Grid truth").
inline constexpr double kObservedGapM = 10.0;

// The truth grid of one scan, in the vehicle frame at `vehicle` (docs/simulator.md, "Grid truth"):
//  obstacle  - a solid present in `frame` reaches below the vehicle's clearance in the cell (3 x 3 samples), or a
//              hole deeper than the vehicle's step limit;
//  drivable  - traversable ground (road; other ground and short grass when the scene says off-road is drivable)
//              reachable from the vehicle cell through traversable cells with height steps <= max_step_m;
//  ground-not-drivable - every other observed cell;
//  unknown   - not observed: no return of this scan fell in the cell, and it does not lie between two
//              consecutive ground returns of one firing group less than kObservedGapM apart (obstacle cells are
//              observed only through a return of their own).
inline TruthGrid make_truth_grid(const World& world, const Pose6& vehicle, const std::vector<Observation>& observed,
                                 const config::GridConfig& gc, int frame) {
  using pipeline::CellClass;
  const Scene& scene = world.scene();
  const VehicleLimits& lim = scene.vehicle;
  TruthGrid g{gc.rows, gc.cols, static_cast<float>(gc.cell_m), gc.vehicle_row, gc.vehicle_col, {}};
  const std::size_t n = static_cast<std::size_t>(gc.rows) * static_cast<std::size_t>(gc.cols);
  g.cls.assign(n, static_cast<uint8_t>(CellClass::kUnknown));
  const Eigen::Isometry3d wv = vehicle.matrix();
  const Eigen::Isometry3d vw = wv.inverse();
  std::vector<float> ground(n);
  // Plain coefficients for the per-cell transforms (this loop runs 9 x 375 000 times per grid).
  const Eigen::Matrix3d rw = wv.linear();
  const Eigen::Vector3d tw = wv.translation();
  auto to_world = [&](double x, double y) {
    return Eigen::Vector2d(rw(0, 0) * x + rw(0, 1) * y + tw.x(), rw(1, 0) * x + rw(1, 1) * y + tw.y());
  };
  const Eigen::Vector3d vz = vw.linear().row(2).transpose();  // vehicle-frame z of a world point
  const double vz_off = vw.translation().z();
  std::vector<uint8_t> obstacle(n, 0), traversable(n, 0);
  const double cell = gc.cell_m;
  for (int r = 0; r < gc.rows; ++r) {
    for (int c = 0; c < gc.cols; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(gc.cols) + static_cast<std::size_t>(c);
      const double xv = (r - gc.vehicle_row + 0.5) * cell, yv = (c - gc.vehicle_col + 0.5) * cell;
      const Eigen::Vector2d pw = to_world(xv, yv);
      const SurfaceSample s = world.surface(pw.x(), pw.y());
      const double zv = vz.dot(Eigen::Vector3d(pw.x(), pw.y(), s.z)) + vz_off;
      ground[i] = static_cast<float>(zv);
      const double depth = s.kind == SurfaceKind::kHole ? world.hole_depth(pw.x(), pw.y()) : 0.0;
      bool blocked = depth > lim.max_step_m;
      for (int k = 0; k < 9 && !blocked; ++k) {
        const double dx = ((k % 3) - 1) * cell / 3, dy = ((k / 3) - 1) * cell / 3;
        const Eigen::Vector2d q = to_world(xv + dx, yv + dy);
        blocked = world.blocked(q.x(), q.y(), frame, lim.clearance_m);
      }
      obstacle[i] = blocked ? 1 : 0;
      bool trav = false;
      switch (s.kind) {
        case SurfaceKind::kRoad: trav = true; break;
        case SurfaceKind::kOther: trav = scene.offroad_drivable; break;
        case SurfaceKind::kGrass: trav = scene.offroad_drivable && s.grass_m <= lim.max_grass_m; break;
        case SurfaceKind::kHole: trav = world.in_road(pw.x(), pw.y()) || scene.offroad_drivable; break;
        case SurfaceKind::kRaised: trav = false; break;
      }
      traversable[i] = (trav && !blocked) ? 1 : 0;
    }
  }

  // Reachability: 4-connected flood fill from the vehicle cell over traversable cells with small steps.
  std::vector<uint8_t> reach(n, 0);
  auto idx = [&](int r, int c) {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(gc.cols) + static_cast<std::size_t>(c);
  };
  std::deque<std::pair<int, int>> queue;
  if (gc.vehicle_row >= 0 && gc.vehicle_row < gc.rows && gc.vehicle_col >= 0 && gc.vehicle_col < gc.cols &&
      traversable[idx(gc.vehicle_row, gc.vehicle_col)]) {
    reach[idx(gc.vehicle_row, gc.vehicle_col)] = 1;
    queue.emplace_back(gc.vehicle_row, gc.vehicle_col);
  }
  while (!queue.empty()) {
    const auto [r, c] = queue.front();
    queue.pop_front();
    const int dr[4] = {1, -1, 0, 0}, dc[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int rr = r + dr[k], cc = c + dc[k];
      if (rr < 0 || rr >= gc.rows || cc < 0 || cc >= gc.cols) continue;
      const std::size_t j = idx(rr, cc);
      if (reach[j] || !traversable[j] || std::abs(ground[j] - ground[idx(r, c)]) > lim.max_step_m) continue;
      reach[j] = 1;
      queue.emplace_back(rr, cc);
    }
  }

  // Observed cells: every return's cell, and the ground between consecutive ground returns of a group.
  std::vector<uint8_t> visible(n, 0);
  auto cell_of = [&](const Eigen::Vector3f& w, int& r, int& c) {
    const Eigen::Vector3d v = vw * w.cast<double>();
    r = static_cast<int>(std::floor(v.x() / cell)) + gc.vehicle_row;
    c = static_cast<int>(std::floor(v.y() / cell)) + gc.vehicle_col;
    return r >= 0 && r < gc.rows && c >= 0 && c < gc.cols;
  };
  auto is_ground = [](uint8_t l) {
    return l == static_cast<uint8_t>(PointLabel::kGroundRoad) || l == static_cast<uint8_t>(PointLabel::kGroundOther) ||
           l == static_cast<uint8_t>(PointLabel::kVegetation);
  };
  std::vector<std::pair<float, std::size_t>> by_distance;
  for (std::size_t a = 0; a < observed.size();) {
    std::size_t b = a;
    by_distance.clear();
    while (b < observed.size() && observed[b].group == observed[a].group) {
      const Observation& ob = observed[b];
      int r = 0, c = 0;
      if (cell_of(ob.point, r, c) && ob.label != static_cast<uint8_t>(PointLabel::kNoise)) visible[idx(r, c)] = 1;
      if (is_ground(ob.label)) by_distance.emplace_back((ob.point - ob.sensor).head<2>().norm(), b);
      ++b;
    }
    std::sort(by_distance.begin(), by_distance.end());
    for (std::size_t k = 1; k < by_distance.size(); ++k) {
      const Eigen::Vector3f p0 = observed[by_distance[k - 1].second].point, p1 = observed[by_distance[k].second].point;
      const double gap = (p1 - p0).head<2>().norm();
      if (gap > kObservedGapM) continue;
      const int steps = static_cast<int>(std::ceil(gap / (0.5 * cell)));
      for (int s2 = 1; s2 < steps; ++s2) {
        int r = 0, c = 0;
        const Eigen::Vector3f q = p0 + (p1 - p0) * (static_cast<float>(s2) / static_cast<float>(steps));
        if (cell_of(q, r, c) && !obstacle[idx(r, c)]) visible[idx(r, c)] = 1;
      }
    }
    a = b;
  }

  for (std::size_t i = 0; i < n; ++i) {
    CellClass k = CellClass::kUnknown;
    if (visible[i]) {
      if (obstacle[i]) k = CellClass::kObstacle;
      else if (reach[i]) k = CellClass::kDrivable;
      else k = CellClass::kGroundNotDrivable;
    }
    g.cls[i] = static_cast<uint8_t>(k);
  }
  return g;
}

}  // namespace drivable::sim
