// The scene as geometry: the ground as a height field z = h(x, y) (smooth base plus bumps, curbs, grass and
// holes) and the solids as analytic boxes and cylinders. Answers the two questions the simulator asks: what does
// a ray hit first (for the sensor) and what is at (x, y) (for the grid truth). World frame, metres.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "tools/simcore/scene.h"

namespace drivable::sim {

// Truth label of a point; values are part of the truth file format (docs/simulator.md).
enum class PointLabel : uint8_t {
  kNone = 0,              // no return
  kGroundRoad = 1,
  kGroundOther = 2,       // sidewalks, curbs, terrain outside the road
  kObstacle = 3,
  kNegativeObstacle = 4,  // inside a pothole or ditch
  kNoise = 5,             // spurious echo, not a surface
  kVegetation = 6,        // grass clutter (scored like SemanticKITTI class 70)
};

enum class SurfaceKind : uint8_t { kRoad, kOther, kRaised, kGrass, kHole };

struct SurfaceSample {
  double z = 0.0;
  SurfaceKind kind = SurfaceKind::kOther;
  double grass_m = 0.0;  // grass height above the ground at this point
};

struct RayHit {
  bool hit = false;
  double t = 0.0;         // metres along the unit direction
  PointLabel label = PointLabel::kNone;
};

// Splitmix64 finaliser: a deterministic hash for noise that does not depend on the standard library's RNGs.
inline uint64_t mix64(uint64_t v) noexcept {
  v += 0x9E3779B97F4A7C15ull;
  v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ull;
  v = (v ^ (v >> 27)) * 0x94D049BB133111EBull;
  return v ^ (v >> 31);
}
// Uniform in [0, 1) from a hash.
inline double unit_from_hash(uint64_t h) noexcept { return static_cast<double>(h >> 11) * 0x1.0p-53; }

inline bool point_in_polygon(const Polygon& poly, double x, double y) noexcept {
  bool inside = false;
  const std::size_t n = poly.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 a = poly[i], b = poly[j];
    if ((a.y > y) != (b.y > y) && x < (b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x) inside = !inside;
  }
  return inside;
}

class World {
 public:
  explicit World(const Scene& scene) : scene_(scene) {
    for (const auto& p : scene_.road) road_.push_back(bounded(p));
    for (const auto& r : scene_.raised) raised_.push_back({bounded(r.polygon), r.height_m});
    for (const auto& g : scene_.grass) grass_.push_back({bounded(g.polygon), g.height_m});
    for (const auto& r : scene_.raised) max_raise_ = std::max(max_raise_, r.height_m);
    for (const auto& g : scene_.grass) max_raise_ = std::max(max_raise_, g.height_m);
    double bump_up = 0.0;
    for (const auto& b : scene_.bumps) bump_up = std::max(bump_up, b.height_m);
    max_raise_ += bump_up;
    const GroundSurface& g = scene_.ground;
    double grade = std::abs(g.grade);
    for (std::size_t i = 1; i < g.profile.size(); ++i)
      grade = std::max(grade, std::abs((g.profile[i].y - g.profile[i - 1].y) / (g.profile[i].x - g.profile[i - 1].x)));
    // Bound on |grad base|: grade, crossfall and the value noise (two octaves, smoothstep slope <= 1.5 / cell).
    base_slope_ = grade + std::abs(g.crossfall) + 6.0 * g.roughness_m / g.roughness_wavelength_m + 0.01;
    for (const auto& s : scene_.shapes) solids_.push_back(make_solid(s));
  }

  [[nodiscard]] const Scene& scene() const noexcept { return scene_; }

  // Smooth base surface (grade or profile, crossfall, roughness), no features.
  [[nodiscard]] double base_height(double x, double y) const noexcept {
    const GroundSurface& g = scene_.ground;
    const double c = std::cos(g.heading_rad), s = std::sin(g.heading_rad);
    const double along = x * c + y * s, lateral = -x * s + y * c;
    double z = g.height_m + g.crossfall * lateral;
    if (g.profile.size() >= 2) {
      z += profile_at(along);
    } else {
      z += g.grade * along;
    }
    if (g.roughness_m > 0.0) {
      const double w = g.roughness_wavelength_m;
      z += g.roughness_m * (value_noise(x / w, y / w, 11) + 0.35 * value_noise(x / (0.4 * w), y / (0.4 * w), 12));
    }
    return z;
  }

  // Ground surface at (x, y) with every feature, and what kind of ground it is.
  [[nodiscard]] SurfaceSample surface(double x, double y) const noexcept {
    SurfaceSample out;
    double z = base_height(x, y);
    for (const auto& b : scene_.bumps) {
      const double r = std::hypot(x - b.centre.x, y - b.centre.y);
      if (r < b.radius_m) z += b.height_m * 0.5 * (1.0 + std::cos(std::numbers::pi * r / b.radius_m));
    }
    double raise = 0.0;
    bool raised = false;
    for (const auto& r : raised_) {
      if (r.area.contains(x, y)) {
        raise = std::max(raise, r.height);
        raised = true;
      }
    }
    bool grass = false;
    double grass_h = 0.0;
    for (const auto& g : grass_) {
      if (g.area.contains(x, y)) {
        grass = true;
        // Blades: high-frequency height noise between 30 % and 100 % of the nominal height.
        const double n = 0.5 * (1.0 + value_noise(x / 0.12, y / 0.12, 21));
        grass_h = std::max(grass_h, g.height * (0.3 + 0.7 * n));
      }
    }
    const double hole = hole_depth(x, y);
    if (hole > 0.0) {
      out.z = z - hole;
      out.kind = SurfaceKind::kHole;
      return out;
    }
    out.z = z + raise + grass_h;
    out.grass_m = grass_h;
    if (grass) out.kind = SurfaceKind::kGrass;
    else if (raised) out.kind = SurfaceKind::kRaised;
    else if (in_road(x, y)) out.kind = SurfaceKind::kRoad;
    else out.kind = SurfaceKind::kOther;
    return out;
  }

  // Depth below the surrounding ground of the holes at (x, y); 0 outside every hole.
  [[nodiscard]] double hole_depth(double x, double y) const noexcept {
    double depth = 0.0;
    for (const auto& h : scene_.holes) {
      if (h.kind == HoleKind::kPothole) {
        if (std::hypot(x - h.a.x, y - h.a.y) < h.radius_m) depth = std::max(depth, h.depth_m);
      } else {
        const double d = segment_distance(h.a, h.b, x, y);
        const double half = h.width_m / 2;
        if (d < half) depth = std::max(depth, h.depth_m * std::min(1.0, (half - d) / (0.5 * half)));
      }
    }
    return depth;
  }

  [[nodiscard]] bool in_road(double x, double y) const noexcept {
    for (const auto& r : road_) {
      if (r.contains(x, y)) return true;
    }
    return false;
  }

  // First surface along origin + t * dir (dir unit length) with t in [t_min, t_max]; solids of `frame` only.
  [[nodiscard]] RayHit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min, double t_max,
                            int frame) const noexcept {
    RayHit best;
    double limit = t_max;
    for (const auto& s : solids_) {
      if (frame < s.first_frame || frame > s.last_frame) continue;
      const double t = s.kind == ShapeKind::kBox ? hit_box(s, o, d, t_min, limit) : hit_cylinder(s, o, d, t_min, limit);
      if (t < limit) {
        limit = t;
        best = {true, t, PointLabel::kObstacle};
      }
    }
    const double tg = march_ground(o, d, t_min, limit);
    if (tg < limit) {
      const Eigen::Vector3d p = o + tg * d;
      // A ray stopped by the far wall of a hole is inside the hole just before the wall.
      const Eigen::Vector3d before = o + std::max(t_min, tg - 0.01) * d;
      const bool hole_wall = surface(before.x(), before.y()).kind == SurfaceKind::kHole;
      best = {true, tg, hole_wall ? PointLabel::kNegativeObstacle : ground_label(surface(p.x(), p.y()))};
    }
    return best;
  }

  static PointLabel ground_label(const SurfaceSample& s) noexcept {
    switch (s.kind) {
      case SurfaceKind::kRoad: return PointLabel::kGroundRoad;
      case SurfaceKind::kHole: return PointLabel::kNegativeObstacle;
      case SurfaceKind::kGrass: return PointLabel::kVegetation;
      case SurfaceKind::kRaised:
      case SurfaceKind::kOther: break;
    }
    return PointLabel::kGroundOther;
  }

  // A solid active in `frame` whose footprint holds (x, y): its bottom and top z. False when none.
  [[nodiscard]] bool solid_at(double x, double y, int frame, double& bottom, double& top) const noexcept {
    bool any = false;
    for (const auto& s : solids_) {
      if (frame < s.first_frame || frame > s.last_frame || !s.footprint_contains(x, y)) continue;
      bottom = any ? std::min(bottom, s.z0) : s.z0;
      top = any ? std::max(top, s.z1) : s.z1;
      any = true;
    }
    return any;
  }

  // True when a solid of `frame` over (x, y) reaches below ground_z + clearance (the vehicle cannot pass).
  // The ground is looked up only under a solid's footprint (this runs nine times per truth-grid cell).
  [[nodiscard]] bool blocked(double x, double y, int frame, double clearance) const noexcept {
    double ground_z = std::numeric_limits<double>::quiet_NaN();
    for (const auto& s : solids_) {
      if (frame < s.first_frame || frame > s.last_frame || !s.footprint_contains(x, y)) continue;
      if (std::isnan(ground_z)) ground_z = surface(x, y).z;
      if (s.z0 < ground_z + clearance && s.z1 > ground_z + 0.02) return true;
    }
    return false;
  }

 private:
  struct Box2 {
    double x0, y0, x1, y1;
  };
  struct BoundedPolygon {
    Polygon poly;
    Box2 box;
    [[nodiscard]] bool contains(double x, double y) const noexcept {
      return x >= box.x0 && x <= box.x1 && y >= box.y0 && y <= box.y1 && point_in_polygon(poly, x, y);
    }
  };
  struct Area {
    BoundedPolygon area;
    double height;
  };
  struct Solid {
    ShapeKind kind;
    double cx, cy, c, s;  // centre and cos/sin of yaw
    double hl, hw, r;     // box half length / half width; cylinder radius
    double z0, z1;        // absolute bottom and top
    int first_frame, last_frame;
    double bx0, by0, bx1, by1;  // footprint bounding box, world frame
    [[nodiscard]] bool footprint_contains(double x, double y) const noexcept {
      if (x < bx0 || x > bx1 || y < by0 || y > by1) return false;
      const double dx = x - cx, dy = y - cy;
      if (kind == ShapeKind::kCylinder) return dx * dx + dy * dy <= r * r;
      const double lx = c * dx + s * dy, ly = -s * dx + c * dy;
      return std::abs(lx) <= hl && std::abs(ly) <= hw;
    }
  };

  static BoundedPolygon bounded(const Polygon& p) {
    Box2 b{1e300, 1e300, -1e300, -1e300};
    for (const auto& v : p) {
      b.x0 = std::min(b.x0, v.x);
      b.y0 = std::min(b.y0, v.y);
      b.x1 = std::max(b.x1, v.x);
      b.y1 = std::max(b.y1, v.y);
    }
    return {p, b};
  }

  Solid make_solid(const Shape& sh) const {
    Solid s{sh.kind, sh.centre.x, sh.centre.y, std::cos(sh.yaw_rad), std::sin(sh.yaw_rad), sh.length_m / 2,
            sh.width_m / 2, sh.radius_m, 0, 0, sh.first_frame, sh.last_frame, 0, 0, 0, 0};
    const double ex = sh.kind == ShapeKind::kCylinder ? sh.radius_m : std::abs(s.c) * s.hl + std::abs(s.s) * s.hw;
    const double ey = sh.kind == ShapeKind::kCylinder ? sh.radius_m : std::abs(s.s) * s.hl + std::abs(s.c) * s.hw;
    s.bx0 = sh.centre.x - ex;
    s.bx1 = sh.centre.x + ex;
    s.by0 = sh.centre.y - ey;
    s.by1 = sh.centre.y + ey;
    // Rest on the lowest ground under the footprint (centre, corners or rim) so no gap opens on a slope.
    double ground = surface(sh.centre.x, sh.centre.y).z;
    for (int k = 0; k < 9; ++k) {
      double px, py;
      if (sh.kind == ShapeKind::kCylinder) {
        const double a = k * std::numbers::pi / 4;
        px = sh.centre.x + sh.radius_m * std::cos(a);
        py = sh.centre.y + sh.radius_m * std::sin(a);
      } else {
        const double lx = (k % 3 - 1) * s.hl, ly = (k / 3 - 1) * s.hw;
        px = sh.centre.x + s.c * lx - s.s * ly;
        py = sh.centre.y + s.s * lx + s.c * ly;
      }
      ground = std::min(ground, surface(px, py).z);
    }
    s.z0 = ground + sh.bottom_m - (sh.bottom_m == 0.0 ? 0.05 : 0.0);
    s.z1 = ground + sh.bottom_m + sh.height_m;
    return s;
  }

  [[nodiscard]] double profile_at(double along) const noexcept {
    const auto& pr = scene_.ground.profile;
    if (along <= pr.front().x) return pr.front().y;
    if (along >= pr.back().x) return pr.back().y;
    const auto it = std::upper_bound(pr.begin(), pr.end(), along, [](double v, const Vec2& p) { return v < p.x; });
    const Vec2 b = *it, a = *(it - 1);
    return a.y + (b.y - a.y) * (along - a.x) / (b.x - a.x);
  }

  // Smooth value noise in [-1, 1] on the unit lattice, deterministic per seed of the scene and `channel`.
  [[nodiscard]] double value_noise(double x, double y, uint64_t channel) const noexcept {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
    const double tx = x - fx, ty = y - fy;
    const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    auto corner = [&](int64_t cx, int64_t cy) {
      const uint64_t h = mix64(scene_.sensor.seed * 0x100000001B3ull ^ mix64(static_cast<uint64_t>(cx) * 73856093u ^
                                                                       static_cast<uint64_t>(cy) * 19349663u ^ channel));
      return 2.0 * unit_from_hash(h) - 1.0;
    };
    const double a = corner(ix, iy), b = corner(ix + 1, iy), c = corner(ix, iy + 1), d = corner(ix + 1, iy + 1);
    return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
  }

  static double segment_distance(Vec2 a, Vec2 b, double x, double y) noexcept {
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double l2 = dx * dx + dy * dy;
    const double t = l2 > 0 ? std::clamp(((x - a.x) * dx + (y - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
    return std::hypot(x - (a.x + t * dx), y - (a.y + t * dy));
  }

  static double hit_box(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                        double t_max) noexcept {
    const double ox = o.x() - s.cx, oy = o.y() - s.cy;
    const double lo[3] = {s.c * ox + s.s * oy, -s.s * ox + s.c * oy, o.z()};
    const double ld[3] = {s.c * d.x() + s.s * d.y(), -s.s * d.x() + s.c * d.y(), d.z()};
    const double mn[3] = {-s.hl, -s.hw, s.z0}, mx[3] = {s.hl, s.hw, s.z1};
    double t0 = t_min, t1 = t_max;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(ld[k]) < 1e-12) {
        if (lo[k] < mn[k] || lo[k] > mx[k]) return std::numeric_limits<double>::infinity();
        continue;
      }
      double a = (mn[k] - lo[k]) / ld[k], b = (mx[k] - lo[k]) / ld[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      if (t0 > t1) return std::numeric_limits<double>::infinity();
    }
    return t0;
  }

  static double hit_cylinder(const Solid& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                             double t_max) noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double ox = o.x() - s.cx, oy = o.y() - s.cy;
    double best = kInf;
    const double a = d.x() * d.x() + d.y() * d.y();
    if (a > 1e-12) {
      const double b = ox * d.x() + oy * d.y();
      const double c = ox * ox + oy * oy - s.r * s.r;
      const double disc = b * b - a * c;
      if (disc >= 0) {
        const double t = (-b - std::sqrt(disc)) / a;  // entry through the side
        const double z = o.z() + t * d.z();
        if (t >= t_min && t <= t_max && z >= s.z0 && z <= s.z1) best = t;
      }
    }
    if (std::abs(d.z()) > 1e-12) {
      for (double zc : {s.z0, s.z1}) {
        const double t = (zc - o.z()) / d.z();
        const double px = ox + t * d.x(), py = oy + t * d.y();
        if (t >= t_min && t <= t_max && px * px + py * py <= s.r * s.r) best = std::min(best, t);
      }
    }
    return best;
  }

  // Ray against the height field. Steps are safe far from the ground: the surface lies below
  // base + max_raise_, and base rises at most base_slope_ per metre, so a ray with clearance g above that bound
  // cannot reach the surface within g / (base_slope_ cos - sin) metres. Near the ground it walks in steps of
  // 1 % of the distance (3 cm .. 0.5 m) and refines a crossing by bisection.
  [[nodiscard]] double march_ground(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_min,
                                    double t_max) const noexcept {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double horiz = std::hypot(d.x(), d.y());
    const double closing = base_slope_ * horiz - d.z();  // how fast the ray approaches the upper bound, per metre
    auto gap = [&](double t) {
      const Eigen::Vector3d p = o + t * d;
      return p.z() - surface(p.x(), p.y()).z;
    };
    double t = t_min;
    if (gap(t) <= 0.0) return t_min;  // starts inside the ground (sensor buried): report the nearest distance
    while (t < t_max) {
      const Eigen::Vector3d p = o + t * d;
      const double clearance = p.z() - (base_height(p.x(), p.y()) + max_raise_);
      double step = std::clamp(0.01 * t, 0.03, 0.5);
      if (clearance > 0.0) {
        if (closing <= 0.0) return kInf;  // climbs at least as fast as the ground can
        step = std::max(step, clearance / closing);
      }
      const double t_next = std::min(t + step, t_max);
      const double g_next = gap(t_next);
      if (g_next <= 0.0) {
        double lo = t, hi = t_next;
        for (int i = 0; i < 20 && hi - lo > 5e-4; ++i) {
          const double mid = 0.5 * (lo + hi);
          (gap(mid) > 0.0 ? lo : hi) = mid;
        }
        return hi;
      }
      if (t_next >= t_max) break;
      t = t_next;
    }
    return kInf;
  }

  const Scene& scene_;
  std::vector<BoundedPolygon> road_;
  std::vector<Area> raised_;
  std::vector<Area> grass_;
  std::vector<Solid> solids_;
  double max_raise_ = 0.0;
  double base_slope_ = 0.0;
};

}  // namespace drivable::sim
