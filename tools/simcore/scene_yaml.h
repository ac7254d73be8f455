// Scene files: YAML text -> Scene, with every problem reported as "file:line:column: key: reason" (the format is
// in docs/simulator.md). Setup code for drivable-sim and the tests; header-only so tools and tests share it
// without a library target.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <numbers>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "tools/simcore/scene.h"

namespace drivable::sim {

struct SceneError {
  std::string file;
  int line = 0;    // 1-based; 0 when unknown
  int column = 0;  // 1-based
  std::string key;
  std::string reason;
  [[nodiscard]] std::string to_string() const {
    return file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + key + ": " + reason;
  }
};

struct SceneResult {
  Scene scene;
  std::vector<SceneError> errors;  // all problems found in one pass
  [[nodiscard]] bool ok() const noexcept { return errors.empty(); }
};

inline constexpr double kMaxGrade = 0.20;  // steepest slope a scene may have (issue 5: "slope up to 20 %")

namespace scene_detail {

inline double deg(double d) { return d * std::numbers::pi / 180.0; }

class Reader {
 public:
  Reader(std::string file, std::vector<SceneError>& errors) : file_(std::move(file)), errors_(errors) {}

  void error(const YAML::Node& at, const std::string& key, const std::string& reason) {
    const YAML::Mark m = at.Mark();
    errors_.push_back({file_, m.line < 0 ? 0 : m.line + 1, m.column < 0 ? 0 : m.column + 1, key, reason});
  }

  // Reports keys of `map` not in `allowed` (a misspelled key must not be ignored silently).
  bool check_map(const YAML::Node& map, const std::string& path, std::initializer_list<std::string_view> allowed) {
    if (!map.IsMap()) {
      error(map, path, "expected a mapping");
      return false;
    }
    for (const auto& kv : map) {
      const auto key = kv.first.as<std::string>();
      bool known = false;
      for (auto a : allowed) known = known || key == a;
      if (!known) error(kv.first, join(path, key), "unknown key");
    }
    return true;
  }

  // Reads map[key] as a number into out when present; checks [lo, hi]. Returns true when the key was present.
  bool number(const YAML::Node& map, const std::string& path, const char* key, double& out, double lo, double hi) {
    const YAML::Node n = map[key];
    if (!n) return false;
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
      error(n, join(path, key), "expected a number");
      return true;
    }
    if (v < lo || v > hi) {
      std::ostringstream s;
      s << "value " << v << " outside [" << lo << ", " << hi << "]";
      error(n, join(path, key), s.str());
      return true;
    }
    out = v;
    return true;
  }

  void required_number(const YAML::Node& map, const std::string& path, const char* key, double& out, double lo,
                       double hi) {
    if (!number(map, path, key, out, lo, hi)) error(map, join(path, key), "required key missing");
  }

  void angle(const YAML::Node& map, const std::string& path, const char* key, double& out_rad, double lo_deg,
             double hi_deg) {
    double d = out_rad * 180.0 / std::numbers::pi;
    if (number(map, path, key, d, lo_deg, hi_deg)) out_rad = deg(d);
  }

  void boolean(const YAML::Node& map, const std::string& path, const char* key, bool& out) {
    const YAML::Node n = map[key];
    if (!n) return;
    bool v = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      error(n, join(path, key), "expected true or false");
      return;
    }
    out = v;
  }

  void text(const YAML::Node& map, const std::string& path, const char* key, std::string& out) {
    const YAML::Node n = map[key];
    if (!n) return;
    if (!n.IsScalar()) {
      error(n, join(path, key), "expected a string");
      return;
    }
    out = n.as<std::string>();
  }

  // [x, y]
  bool point(const YAML::Node& n, const std::string& path, Vec2& out) {
    if (!n.IsSequence() || n.size() != 2) {
      error(n, path, "expected a point [x, y] in metres");
      return false;
    }
    double v[2] = {0.0, 0.0};
    for (std::size_t i = 0; i < 2; ++i) {
      if (!n[i].IsScalar() || !YAML::convert<double>::decode(n[i], v[i]) || !std::isfinite(v[i])) {
        error(n[i], path, "expected a number");
        return false;
      }
    }
    out = {v[0], v[1]};
    return true;
  }

  bool polygon(const YAML::Node& n, const std::string& path, Polygon& out) {
    if (!n.IsSequence() || n.size() < 3) {
      error(n, path, "expected a polygon: a list of at least 3 points [x, y]");
      return false;
    }
    out.clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      Vec2 p;
      if (!point(n[i], path + "[" + std::to_string(i) + "]", p)) return false;
      out.push_back(p);
    }
    return true;
  }

  // An area given as `polygon: [...]` or as a strip `from: [x, y], to: [x, y], width_m: W`.
  bool area(const YAML::Node& map, const std::string& path, Polygon& out) {
    if (map["polygon"]) return polygon(map["polygon"], join(path, "polygon"), out);
    Vec2 a, b;
    double w = 0.0;
    if (!map["from"] || !map["to"]) {
      error(map, path, "expected polygon, or from + to + width_m");
      return false;
    }
    if (!point(map["from"], join(path, "from"), a) || !point(map["to"], join(path, "to"), b)) return false;
    required_number(map, path, "width_m", w, 0.01, 1000.0);
    if (w <= 0.0) return false;
    out = strip(a, b, w);
    return true;
  }

  static Polygon strip(Vec2 a, Vec2 b, double width) {
    const double dx = b.x - a.x, dy = b.y - a.y;
    const double len = std::hypot(dx, dy);
    const double nx = len > 0 ? -dy / len * width / 2 : 0.0, ny = len > 0 ? dx / len * width / 2 : width / 2;
    return {{a.x - nx, a.y - ny}, {b.x - nx, b.y - ny}, {b.x + nx, b.y + ny}, {a.x + nx, a.y + ny}};
  }

  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }

 private:
  std::string file_;
  std::vector<SceneError>& errors_;
};

inline void parse_ground(Reader& r, const YAML::Node& g, Scene& s) {
  const std::string p = "ground";
  if (!r.check_map(g, p, {"height_m", "heading_deg", "grade_percent", "profile", "crossfall_percent", "roughness_m",
                          "roughness_wavelength_m"}))
    return;
  GroundSurface& gs = s.ground;
  r.number(g, p, "height_m", gs.height_m, -1000, 1000);
  r.angle(g, p, "heading_deg", gs.heading_rad, -360, 360);
  double grade_pct = gs.grade * 100;
  if (r.number(g, p, "grade_percent", grade_pct, -kMaxGrade * 100, kMaxGrade * 100)) gs.grade = grade_pct / 100;
  double cross_pct = gs.crossfall * 100;
  if (r.number(g, p, "crossfall_percent", cross_pct, -10, 10)) gs.crossfall = cross_pct / 100;
  r.number(g, p, "roughness_m", gs.roughness_m, 0, 0.5);
  r.number(g, p, "roughness_wavelength_m", gs.roughness_wavelength_m, 0.1, 100);
  if (const YAML::Node prof = g["profile"]) {
    if (!prof.IsSequence() || prof.size() < 2) {
      r.error(prof, "ground.profile", "expected at least two points [s_m, z_m]");
      return;
    }
    for (std::size_t i = 0; i < prof.size(); ++i) {
      Vec2 q;
      const std::string key = "ground.profile[" + std::to_string(i) + "]";
      if (!r.point(prof[i], key, q)) return;
      if (!gs.profile.empty()) {
        const Vec2 prev = gs.profile.back();
        if (q.x <= prev.x) {
          r.error(prof[i], key, "s must increase along the profile");
          return;
        }
        if (std::abs(q.y - prev.y) / (q.x - prev.x) > kMaxGrade + 1e-9) {
          r.error(prof[i], key, "segment steeper than 20 %");
          return;
        }
      }
      gs.profile.push_back(q);
    }
  }
}

inline void parse_holes(Reader& r, const YAML::Node& list, Scene& s) {
  if (!list.IsSequence()) return r.error(list, "holes", "expected a list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node h = list[i];
    const std::string p = "holes[" + std::to_string(i) + "]";
    if (!r.check_map(h, p, {"kind", "x", "y", "radius_m", "from", "to", "width_m", "depth_m"})) continue;
    Hole hole;
    std::string kind;
    r.text(h, p, "kind", kind);
    r.required_number(h, p, "depth_m", hole.depth_m, 0.02, 10);
    if (kind == "pothole") {
      hole.kind = HoleKind::kPothole;
      r.required_number(h, p, "x", hole.a.x, -1e4, 1e4);
      r.required_number(h, p, "y", hole.a.y, -1e4, 1e4);
      r.required_number(h, p, "radius_m", hole.radius_m, 0.05, 50);
    } else if (kind == "ditch") {
      hole.kind = HoleKind::kDitch;
      if (!h["from"] || !h["to"]) {
        r.error(h, p, "a ditch needs from and to");
        continue;
      }
      r.point(h["from"], p + ".from", hole.a);
      r.point(h["to"], p + ".to", hole.b);
      r.required_number(h, p, "width_m", hole.width_m, 0.1, 50);
    } else {
      r.error(h["kind"] ? h["kind"] : h, p + ".kind", "expected pothole or ditch");
      continue;
    }
    s.holes.push_back(hole);
  }
}

inline void parse_frames(Reader& r, const YAML::Node& o, const std::string& p, Shape& shape) {
  const YAML::Node f = o["frames"];
  if (!f) return;
  int v[2] = {0, 0};
  if (!f.IsSequence() || f.size() != 2 || !YAML::convert<int>::decode(f[0], v[0]) ||
      !YAML::convert<int>::decode(f[1], v[1]) || v[0] < 0 || v[1] < v[0]) {
    r.error(f, p + ".frames", "expected [first, last] frame indices, 0 <= first <= last");
    return;
  }
  shape.first_frame = v[0];
  shape.last_frame = v[1];
}

inline void parse_obstacles(Reader& r, const YAML::Node& list, Scene& s) {
  if (!list.IsSequence()) return r.error(list, "obstacles", "expected a list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node o = list[i];
    const std::string p = "obstacles[" + std::to_string(i) + "]";
    if (!r.check_map(o, p, {"type", "name", "x", "y", "yaw_deg", "length_m", "width_m", "height_m", "radius_m",
                            "bottom_m", "from", "to", "thickness_m", "frames"}))
      continue;
    std::string type;
    r.text(o, p, "type", type);
    Shape sh;
    sh.name = type + "#" + std::to_string(i);
    r.text(o, p, "name", sh.name);
    parse_frames(r, o, p, sh);
    r.angle(o, p, "yaw_deg", sh.yaw_rad, -360, 360);
    r.number(o, p, "bottom_m", sh.bottom_m, 0, 50);
    const bool needs_centre = type != "wall";
    if (needs_centre) {
      r.required_number(o, p, "x", sh.centre.x, -1e4, 1e4);
      r.required_number(o, p, "y", sh.centre.y, -1e4, 1e4);
    }
    if (type == "box" || type == "overhang") {
      r.required_number(o, p, "length_m", sh.length_m, 0.01, 500);
      r.required_number(o, p, "width_m", sh.width_m, 0.01, 500);
      r.required_number(o, p, "height_m", sh.height_m, 0.01, 100);
      if (type == "overhang" && !o["bottom_m"]) r.error(o, p + ".bottom_m", "an overhang needs bottom_m");
      s.shapes.push_back(sh);
    } else if (type == "cylinder" || type == "pole" || type == "pedestrian") {
      sh.kind = ShapeKind::kCylinder;
      sh.radius_m = type == "pole" ? 0.08 : type == "pedestrian" ? 0.25 : sh.radius_m;
      sh.height_m = type == "pole" ? 4.0 : type == "pedestrian" ? 1.75 : sh.height_m;
      r.number(o, p, "radius_m", sh.radius_m, 0.01, 50);
      if (type == "cylinder") r.required_number(o, p, "height_m", sh.height_m, 0.01, 100);
      else r.number(o, p, "height_m", sh.height_m, 0.01, 100);
      s.shapes.push_back(sh);
    } else if (type == "car") {
      // Body from 0.2 m (ground clearance) to 55 % of the height; cabin above it over the middle 55 % of the length.
      double len = 4.5, wid = 1.8, hgt = 1.5;
      r.number(o, p, "length_m", len, 1, 20);
      r.number(o, p, "width_m", wid, 0.5, 5);
      r.number(o, p, "height_m", hgt, 0.8, 5);
      Shape body = sh;
      body.length_m = len;
      body.width_m = wid;
      body.bottom_m = 0.2;
      body.height_m = 0.55 * hgt - 0.2;
      Shape cabin = sh;
      cabin.length_m = 0.55 * len;
      cabin.width_m = 0.9 * wid;
      cabin.bottom_m = 0.55 * hgt;
      cabin.height_m = 0.45 * hgt;
      s.shapes.push_back(body);
      s.shapes.push_back(cabin);
    } else if (type == "wall") {
      Vec2 a, b;
      if (!o["from"] || !o["to"]) {
        r.error(o, p, "a wall needs from and to");
        continue;
      }
      if (!r.point(o["from"], p + ".from", a) || !r.point(o["to"], p + ".to", b)) continue;
      double thick = 0.2;
      r.number(o, p, "thickness_m", thick, 0.01, 10);
      r.required_number(o, p, "height_m", sh.height_m, 0.01, 100);
      sh.centre = {(a.x + b.x) / 2, (a.y + b.y) / 2};
      sh.length_m = std::max(0.01, std::hypot(b.x - a.x, b.y - a.y));
      sh.width_m = thick;
      sh.yaw_rad = std::atan2(b.y - a.y, b.x - a.x);
      s.shapes.push_back(sh);
    } else {
      r.error(o["type"] ? o["type"] : o, p + ".type",
              "expected box, cylinder, pole, pedestrian, car, wall or overhang");
    }
  }
}

inline void parse_areas(Reader& r, const YAML::Node& list, const std::string& name, bool with_height, double lo,
                        double hi, std::vector<Polygon>& polys, std::vector<double>& heights) {
  if (!list.IsSequence()) return r.error(list, name, "expected a list");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node a = list[i];
    const std::string p = name + "[" + std::to_string(i) + "]";
    Polygon poly;
    if (a.IsSequence()) {
      if (with_height) {
        r.error(a, p, "expected a mapping with polygon (or from/to/width_m) and height_m");
        continue;
      }
      if (r.polygon(a, p, poly)) polys.push_back(poly);
      continue;
    }
    if (!r.check_map(a, p, {"polygon", "from", "to", "width_m", "height_m"})) continue;
    if (!r.area(a, p, poly)) continue;
    double h = 0.0;
    if (with_height) r.required_number(a, p, "height_m", h, lo, hi);
    polys.push_back(poly);
    heights.push_back(h);
  }
}

}  // namespace scene_detail

inline SceneResult parse_scene(const std::string& text, const std::string& file) {
  using scene_detail::deg;
  SceneResult res;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    res.errors.push_back({file, e.mark.line + 1, e.mark.column + 1, "", e.msg});
    return res;
  }
  scene_detail::Reader r(file, res.errors);
  Scene& s = res.scene;
  if (!root || !root.IsMap()) {
    res.errors.push_back({file, 1, 1, "", "a scene file is a YAML mapping"});
    return res;
  }
  r.check_map(root, "", {"name", "description", "seed", "ground", "bumps", "holes", "road", "sidewalks", "grass",
                         "obstacles", "offroad_drivable", "trajectory", "vehicle", "sensor"});
  r.text(root, "", "name", s.name);
  if (s.name.empty()) r.error(root, "name", "required key missing");
  r.text(root, "", "description", s.description);
  double seed = 1;
  if (r.number(root, "", "seed", seed, 0, 1e15)) s.sensor.seed = static_cast<uint64_t>(seed);
  r.boolean(root, "", "offroad_drivable", s.offroad_drivable);
  if (const YAML::Node g = root["ground"]) scene_detail::parse_ground(r, g, s);
  if (const YAML::Node b = root["bumps"]) {
    if (!b.IsSequence()) r.error(b, "bumps", "expected a list");
    for (std::size_t i = 0; b.IsSequence() && i < b.size(); ++i) {
      const std::string p = "bumps[" + std::to_string(i) + "]";
      if (!r.check_map(b[i], p, {"x", "y", "radius_m", "height_m"})) continue;
      Bump bump;
      r.required_number(b[i], p, "x", bump.centre.x, -1e4, 1e4);
      r.required_number(b[i], p, "y", bump.centre.y, -1e4, 1e4);
      r.required_number(b[i], p, "radius_m", bump.radius_m, 0.1, 100);
      r.required_number(b[i], p, "height_m", bump.height_m, -2, 2);
      s.bumps.push_back(bump);
    }
  }
  if (const YAML::Node h = root["holes"]) scene_detail::parse_holes(r, h, s);
  std::vector<double> unused;
  if (const YAML::Node a = root["road"]) scene_detail::parse_areas(r, a, "road", false, 0, 0, s.road, unused);
  if (const YAML::Node a = root["sidewalks"]) {
    std::vector<Polygon> polys;
    std::vector<double> heights;
    scene_detail::parse_areas(r, a, "sidewalks", true, 0.02, 1.0, polys, heights);
    for (std::size_t i = 0; i < polys.size(); ++i) s.raised.push_back({polys[i], heights[i]});
  }
  if (const YAML::Node a = root["grass"]) {
    std::vector<Polygon> polys;
    std::vector<double> heights;
    scene_detail::parse_areas(r, a, "grass", true, 0.02, 3.0, polys, heights);
    for (std::size_t i = 0; i < polys.size(); ++i) s.grass.push_back({polys[i], heights[i]});
  }
  if (const YAML::Node o = root["obstacles"]) scene_detail::parse_obstacles(r, o, s);
  if (const YAML::Node t = root["trajectory"]) {
    const std::string p = "trajectory";
    if (r.check_map(t, p, {"x", "y", "yaw_deg", "speed_mps", "yaw_rate_dps", "follow_ground", "wheelbase_m",
                           "track_m", "sway_roll_deg", "sway_pitch_deg", "sway_period_s"})) {
      Trajectory& tr = s.trajectory;
      r.number(t, p, "x", tr.x_m, -1e4, 1e4);
      r.number(t, p, "y", tr.y_m, -1e4, 1e4);
      r.angle(t, p, "yaw_deg", tr.yaw_rad, -360, 360);
      r.number(t, p, "speed_mps", tr.speed_mps, 0, 60);
      r.angle(t, p, "yaw_rate_dps", tr.yaw_rate_rps, -90, 90);
      r.boolean(t, p, "follow_ground", tr.follow_ground);
      r.number(t, p, "wheelbase_m", tr.wheelbase_m, 0.5, 10);
      r.number(t, p, "track_m", tr.track_m, 0.5, 5);
      r.angle(t, p, "sway_roll_deg", tr.sway_roll_rad, 0, 15);
      r.angle(t, p, "sway_pitch_deg", tr.sway_pitch_rad, 0, 15);
      r.number(t, p, "sway_period_s", tr.sway_period_s, 0.05, 100);
    }
  }
  if (const YAML::Node v = root["vehicle"]) {
    if (r.check_map(v, "vehicle", {"clearance_m", "max_step_m", "max_grass_m"})) {
      r.number(v, "vehicle", "clearance_m", s.vehicle.clearance_m, 0.5, 10);
      r.number(v, "vehicle", "max_step_m", s.vehicle.max_step_m, 0.01, 1);
      r.number(v, "vehicle", "max_grass_m", s.vehicle.max_grass_m, 0, 3);
    }
  }
  if (const YAML::Node se = root["sensor"]) {
    const std::string p = "sensor";
    if (r.check_map(se, p, {"mount", "rpm", "range_sigma_m", "dropout", "spurious_rate"})) {
      SensorSettings& ss = s.sensor;
      if (const YAML::Node m = se["mount"]) {
        double v[6] = {0, 0, 0, 0, 0, 0};
        bool good = m.IsSequence() && m.size() == 6;
        for (std::size_t i = 0; good && i < 6; ++i) good = YAML::convert<double>::decode(m[i], v[i]);
        if (!good || std::abs(v[3]) > 45 || std::abs(v[4]) > 45 || std::abs(v[5]) > 360 || v[2] < 0.1 || v[2] > 10) {
          r.error(m, "sensor.mount",
                  "expected [x_m, y_m, z_m, roll_deg, pitch_deg, yaw_deg], z 0.1..10 m, roll/pitch within 45 deg");
        } else {
          ss.mount_x_m = v[0];
          ss.mount_y_m = v[1];
          ss.mount_z_m = v[2];
          ss.mount_roll_rad = deg(v[3]);
          ss.mount_pitch_rad = deg(v[4]);
          ss.mount_yaw_rad = deg(v[5]);
        }
      }
      r.number(se, p, "rpm", ss.rpm, 300, 1200);
      r.number(se, p, "range_sigma_m", ss.range_sigma_m, 0, 1);
      r.number(se, p, "dropout", ss.dropout, 0, 0.9);
      r.number(se, p, "spurious_rate", ss.spurious_rate, 0, 0.5);
    }
  }
  return res;
}

inline SceneResult load_scene_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    SceneResult res;
    res.errors.push_back({path, 0, 0, "", "cannot open the file"});
    return res;
  }
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_scene(buf.str(), path);
}

}  // namespace drivable::sim
