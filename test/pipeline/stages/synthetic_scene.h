// A synthetic LiDAR scene for the perception tests and benchmarks, ray-cast analytically: a flat road at z = 0
// between two curbs (|y| <= road_half_width), sidewalks on top of the curbs, and an optional box standing on the
// road. The sensor sits at (vehicle_x, 0, height) with roll / pitch (config::Pose convention: sensor-to-vehicle
// rotation Ry(pitch) * Rx(roll)). Every pixel also gets the surface it hit, which is the ground truth.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "config/config.h"
#include "drivers/common/scan_assembler.h"
#include "pipeline/stages/stage.h"

namespace drivable::test {

enum class Surface : uint8_t { kNone, kRoad, kSidewalk, kCurb, kBox };

struct Box {
  float x0 = 10.0f, x1 = 12.0f, y0 = -1.0f, y1 = 1.0f, z1 = 1.5f;  // metres, world frame, standing on z = 0
};

struct SceneParams {
  int rows = 64, cols = 2048;
  float height_m = 1.73f;
  float roll_deg = 0.0f, pitch_deg = 0.0f;
  float vehicle_x = 0.0f;          // world x of the vehicle origin
  float road_half_width_m = 5.1f;
  float curb_m = 0.15f;
  bool with_box = true;
  Box box;
  float max_range_m = 120.0f;
  bool vehicle_frame = true;       // points in the vehicle frame (mount applied) or in the sensor frame
};

// 64 beams from +2 to -24.33 degrees: 32 at 1/3-degree steps down to -8.33, 32 at 1/2-degree steps below -8.83
// (the layout of the Velodyne HDL-64E S2 user manual, rounded). Ascending order, as the range image rows.
inline std::vector<float> hdl64_like_elevations() {
  std::vector<float> e;
  for (int k = 31; k >= 0; --k) e.push_back(-8.83f - 15.5f * static_cast<float>(k) / 31.0f);
  for (int k = 31; k >= 0; --k) e.push_back(2.0f - 10.33f * static_cast<float>(k) / 31.0f);
  return e;
}

// Evenly spaced beams from `lowest` to `highest` degrees (VLP-16-like: -15..15, 16 rows).
inline std::vector<float> even_elevations(int rows, float lowest, float highest) {
  std::vector<float> e;
  for (int r = 0; r < rows; ++r) e.push_back(lowest + (highest - lowest) * static_cast<float>(r) / static_cast<float>(rows - 1));
  return e;
}

inline drivers::ImageGeometry make_test_geometry(const std::vector<float>& elevations, int cols) {
  drivers::ImageGeometry g;
  g.rows = static_cast<int>(elevations.size());
  g.cols = cols;
  for (int r = 0; r < g.rows; ++r) {
    g.row_elevation_deg[static_cast<std::size_t>(r)] = elevations[static_cast<std::size_t>(r)];
    g.row_to_laser[static_cast<std::size_t>(r)] = r;
    g.laser_to_row[static_cast<std::size_t>(r)] = r;
  }
  return g;
}

inline config::Config make_test_config(const SceneParams& p) {
  config::Config c;
  c.source_file = "<test>";
  config::SensorConfig s;
  s.id = "test";
  s.model = "hdl64e-s2";
  if (p.vehicle_frame) s.mount = config::Pose{0.0, 0.0, p.height_m, p.roll_deg, p.pitch_deg, 0.0};
  c.sensors.push_back(s);
  return c;
}

struct Rotation {
  std::array<float, 9> m{};
  static Rotation from(float roll_deg, float pitch_deg) {
    const double r = roll_deg * std::numbers::pi / 180.0, p = pitch_deg * std::numbers::pi / 180.0;
    const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p);
    Rotation out;
    out.m = {static_cast<float>(cp), static_cast<float>(sp * sr), static_cast<float>(sp * cr), 0.0f,
             static_cast<float>(cr), static_cast<float>(-sr),     static_cast<float>(-sp),      static_cast<float>(cp * sr),
             static_cast<float>(cp * cr)};
    return out;
  }
};

// Entry distance of the ray o + t w into the box (slab method), +inf when it misses.
inline float box_hit(const Box& b, const std::array<float, 3>& o, const std::array<float, 3>& w) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  const std::array<float, 3> lo{b.x0, b.y0, 0.0f}, hi{b.x1, b.y1, b.z1};
  float t0 = 0.0f, t1 = kInf;
  for (int k = 0; k < 3; ++k) {
    const auto kk = static_cast<std::size_t>(k);
    if (std::fabs(w[kk]) < 1e-9f) {
      if (o[kk] < lo[kk] || o[kk] > hi[kk]) return kInf;
      continue;
    }
    float a = (lo[kk] - o[kk]) / w[kk], c = (hi[kk] - o[kk]) / w[kk];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return kInf;
  }
  return t0 > 0.0f ? t0 : kInf;
}

// Fills layer 0 of `scan.image` (allocated rows x cols) and `surface` (one entry per pixel); `truth_x`, `truth_y`
// get the hit positions in the vehicle frame whatever frame the scan is in.
inline void render_scene(const SceneParams& p, const std::vector<float>& elevations, drivers::Scan& scan,
                         std::vector<uint8_t>& surface, std::vector<float>& truth_x, std::vector<float>& truth_y) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  constexpr float kDeg = std::numbers::pi_v<float> / 180.0f;
  auto& im = scan.image;
  surface.assign(static_cast<std::size_t>(p.rows * p.cols), static_cast<uint8_t>(Surface::kNone));
  truth_x.assign(surface.size(), 0.0f);
  truth_y.assign(surface.size(), 0.0f);
  scan.frame = p.vehicle_frame ? drivers::ScanFrame::kVehicle : drivers::ScanFrame::kSensor;
  for (int r = 0; r < p.rows; ++r) im.row_elevation_deg[static_cast<std::size_t>(r)] = elevations[static_cast<std::size_t>(r)];
  const Rotation rot = Rotation::from(p.roll_deg, p.pitch_deg);
  const std::array<float, 3> o{p.vehicle_x, 0.0f, p.height_m};
  const float wh = p.road_half_width_m;
  for (int r = 0; r < p.rows; ++r) {
    const float e = elevations[static_cast<std::size_t>(r)] * kDeg;
    for (int c = 0; c < p.cols; ++c) {
      const float a = (static_cast<float>(c) + 0.5f) * 2.0f * std::numbers::pi_v<float> / static_cast<float>(p.cols);
      const std::array<float, 3> d{std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)};
      const auto& m = rot.m;
      const std::array<float, 3> w{m[0] * d[0] + m[1] * d[1] + m[2] * d[2], m[3] * d[0] + m[4] * d[1] + m[5] * d[2],
                                   m[6] * d[0] + m[7] * d[1] + m[8] * d[2]};
      float best = kInf;
      Surface hit = Surface::kNone;
      const auto consider = [&](float t, Surface s) {
        if (t > 1e-4f && t < best) {
          best = t;
          hit = s;
        }
      };
      if (w[2] < 0.0f) {
        const float tr = -o[2] / w[2];
        if (std::fabs(o[1] + tr * w[1]) <= wh) consider(tr, Surface::kRoad);
        const float ts = (p.curb_m - o[2]) / w[2];
        if (ts > 0.0f && std::fabs(o[1] + ts * w[1]) > wh) consider(ts, Surface::kSidewalk);
      }
      if (std::fabs(w[1]) > 1e-9f) {
        for (float side : {wh, -wh}) {
          const float t = (side - o[1]) / w[1];
          const float z = o[2] + t * w[2];
          if (z >= 0.0f && z <= p.curb_m) consider(t, Surface::kCurb);
        }
      }
      if (p.with_box) consider(box_hit(p.box, o, w), Surface::kBox);
      const int i = r * p.cols + c;
      const auto ui = static_cast<std::size_t>(i);
      if (hit == Surface::kNone || best > p.max_range_m) {
        im.range_m[ui] = 0.0f;
        continue;
      }
      surface[ui] = static_cast<uint8_t>(hit);
      truth_x[ui] = o[0] + best * w[0] - p.vehicle_x;
      truth_y[ui] = o[1] + best * w[1];
      im.range_m[ui] = best;
      im.azimuth_deg[ui] = a / kDeg;
      if (p.vehicle_frame) {
        im.x[ui] = o[0] + best * w[0] - p.vehicle_x;
        im.y[ui] = o[1] + best * w[1];
        im.z[ui] = o[2] + best * w[2];
      } else {
        im.x[ui] = best * d[0];
        im.y[ui] = best * d[1];
        im.z[ui] = best * d[2];
      }
    }
  }
}

[[nodiscard]] inline bool is_ground_surface(uint8_t s) {
  return s == static_cast<uint8_t>(Surface::kRoad) || s == static_cast<uint8_t>(Surface::kSidewalk) ||
         s == static_cast<uint8_t>(Surface::kCurb);
}

// Drivable truth of a cell centre (vehicle frame): on the road, off the box, and visible from the sensor.
[[nodiscard]] inline bool truly_drivable(const SceneParams& p, float x, float y) {
  const float wx = x + p.vehicle_x;
  if (std::fabs(y) >= p.road_half_width_m) return false;
  if (p.with_box && wx >= p.box.x0 && wx <= p.box.x1 && y >= p.box.y0 && y <= p.box.y1) return false;
  if (!p.with_box) return true;
  const std::array<float, 3> o{p.vehicle_x, 0.0f, p.height_m};
  const std::array<float, 3> w{wx - o[0], y, -p.height_m};
  return !(box_hit(p.box, o, w) < 1.0f);
}

// Ground coverage of the scan: per 1-degree azimuth bin of the vehicle frame, the farthest ground hit (metres).
// A cell beyond it cannot be observed by this sensor and mount, so it is left out of the drivable score.
inline std::vector<float> ground_coverage(const std::vector<uint8_t>& surface, const std::vector<float>& x,
                                          const std::vector<float>& y) {
  std::vector<float> reach(360, 0.0f);
  for (std::size_t i = 0; i < surface.size(); ++i) {
    if (!is_ground_surface(surface[i])) continue;
    float a = std::atan2(y[i], x[i]) * 180.0f / std::numbers::pi_v<float>;
    if (a < 0.0f) a += 360.0f;
    auto& r = reach[static_cast<std::size_t>(std::min(359, static_cast<int>(a)))];
    r = std::max(r, std::hypot(x[i], y[i]));
  }
  return reach;
}

[[nodiscard]] inline bool covered(const std::vector<float>& reach, float x, float y) {
  float a = std::atan2(y, x) * 180.0f / std::numbers::pi_v<float>;
  if (a < 0.0f) a += 360.0f;
  return std::hypot(x, y) <= reach[static_cast<std::size_t>(std::min(359, static_cast<int>(a)))];
}

// A frame with the scene rendered into it, sized for `config`.
struct SceneFrame {
  pipeline::Frame frame;
  std::vector<uint8_t> surface;
  std::vector<float> truth_x, truth_y;  // vehicle frame
};

inline void make_scene_frame(const config::Config& config, const SceneParams& p, const std::vector<float>& elevations,
                             SceneFrame& out) {
  out.frame.allocate(config, p.rows, p.cols, 1);
  render_scene(p, elevations, out.frame.scan, out.surface, out.truth_x, out.truth_y);
}

}  // namespace drivable::test
