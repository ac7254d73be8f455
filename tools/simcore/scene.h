// A simulated scene as plain values: ground surface, road and raised areas, clutter, obstacles, the vehicle's
// trajectory and the sensor's settings. Built once by parse_scene() (tools/simcore/scene_yaml.h) from the YAML
// format described in docs/simulator.md. World frame = odometry frame: metres, x east/forward at start, y left,
// z up; angles in radians unless a name says _deg.
#pragma once

#include <climits>
#include <cstdint>
#include <string>
#include <vector>

namespace drivable::sim {

struct Vec2 {
  double x = 0.0, y = 0.0;
};

using Polygon = std::vector<Vec2>;  // simple polygon, vertices in order (either winding), world frame

// The smooth base surface. Along-axis s = x cos(heading) + y sin(heading); lateral l = -x sin + y cos (left +).
struct GroundSurface {
  double height_m = 0.0;           // z at s = 0, l = 0
  double heading_rad = 0.0;        // direction of the grade / profile axis
  double grade = 0.0;              // dz/ds (0.08 = 8 % uphill along the heading); ignored when profile is set
  std::vector<Vec2> profile;       // (s, z) points, ascending s, piecewise linear; z held flat outside the ends
  double crossfall = 0.0;          // dz/dl (0.02 = 2 % rising to the left)
  double roughness_m = 0.0;        // amplitude of smooth random relief (value noise), metres
  double roughness_wavelength_m = 1.5;
};

// A smooth raised (height > 0) or sunken bump with a raised-cosine profile. Sunken bumps are gentle dips,
// ground; sharp negative obstacles are Holes.
struct Bump {
  Vec2 centre;
  double radius_m = 1.0;
  double height_m = 0.1;
};

enum class HoleKind : uint8_t { kPothole, kDitch };

// A negative obstacle. Pothole: disc of radius_m with vertical walls and a flat bottom. Ditch: along the segment
// from a to b, width_m across, full depth over the inner half of the width and sloped sides over the rest.
struct Hole {
  HoleKind kind = HoleKind::kPothole;
  Vec2 a, b;               // pothole: a = centre
  double radius_m = 0.5;   // pothole
  double width_m = 1.0;    // ditch
  double depth_m = 0.2;
};

// Raised ground with a vertical edge (a curb): sidewalks, traffic islands, platforms.
struct RaisedArea {
  Polygon polygon;
  double height_m = 0.15;
};

// Clutter: grass or low vegetation whose top is height_m scaled by high-frequency noise (0.3..1).
struct GrassArea {
  Polygon polygon;
  double height_m = 0.3;
};

enum class ShapeKind : uint8_t { kBox, kCylinder };

// One analytic solid. Boxes turn about z by yaw_rad; cylinders are vertical. bottom_m is above the lowest ground
// under the footprint, so a box with bottom_m 2.6 is an overhang a car passes under.
struct Shape {
  std::string name;      // from the scene file (a car yields two shapes of the same name)
  ShapeKind kind = ShapeKind::kBox;
  Vec2 centre;
  double yaw_rad = 0.0;
  double length_m = 1.0;   // box, along its own x
  double width_m = 1.0;    // box, along its own y
  double radius_m = 0.3;   // cylinder
  double bottom_m = 0.0;
  double height_m = 1.0;   // from bottom to top
  int first_frame = 0;     // present in frames first_frame..last_frame (inclusive)
  int last_frame = INT_MAX;
};

// Ego motion: constant speed and yaw rate from a start pose; with follow_ground the vehicle sits on the terrain
// (z, pitch, roll from the ground under its wheels); sway adds a sinusoidal pitch and roll on top.
struct Trajectory {
  double x_m = 0.0, y_m = 0.0, yaw_rad = 0.0;
  double speed_mps = 0.0;
  double yaw_rate_rps = 0.0;
  bool follow_ground = true;
  double wheelbase_m = 2.7;
  double track_m = 1.6;
  double sway_roll_rad = 0.0;    // amplitude
  double sway_pitch_rad = 0.0;   // amplitude
  double sway_period_s = 1.0;
};

// What the vehicle can drive over; defines the drivable truth (docs/simulator.md, "Grid truth").
struct VehicleLimits {
  double clearance_m = 2.2;   // solids whose bottom is higher than this above the ground do not block
  double max_step_m = 0.1;    // largest height difference between neighbouring cells it drives across
  double max_grass_m = 0.2;   // taller grass is not drivable
};

// Sensor settings of the scene; the command line may override the mount and the model.
struct SensorSettings {
  double mount_x_m = 0.0, mount_y_m = 0.0, mount_z_m = 1.8;  // vehicle frame
  double mount_roll_rad = 0.0, mount_pitch_rad = 0.0, mount_yaw_rad = 0.0;
  double rpm = 600.0;
  double range_sigma_m = 0.01;   // Gaussian range noise, 1 sigma
  double dropout = 0.0;          // probability a return is lost
  double spurious_rate = 0.0;    // probability a beam returns a spurious short echo (dust, rain): label noise
  uint64_t seed = 1;
};

struct Scene {
  std::string name;
  std::string description;
  GroundSurface ground;
  std::vector<Bump> bumps;
  std::vector<Hole> holes;
  std::vector<Polygon> road;          // road area; ground points inside are ground-road
  std::vector<RaisedArea> raised;     // sidewalks and other curbed areas (ground-other, not drivable)
  std::vector<GrassArea> grass;
  std::vector<Shape> shapes;
  // Ground outside the road (not raised, not grass) is drivable when reachable. false makes only the road area
  // drivable: a semantic truth that no geometric method can meet where terrain and road are alike.
  bool offroad_drivable = true;
  Trajectory trajectory;
  VehicleLimits vehicle;
  SensorSettings sensor;
};

}  // namespace drivable::sim
