// Scene files: the parser accepts the documented format, reports each problem with its line and key, and every
// scene of the library in test/scenes/ parses cleanly.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "test/support/test_paths.h"
#include "tools/simcore/scene_yaml.h"

namespace drivable::sim {
namespace {

bool has_error(const SceneResult& r, const std::string& key, const std::string& reason_part, int line) {
  for (const auto& e : r.errors) {
    if (e.key == key && e.reason.find(reason_part) != std::string::npos && (line == 0 || e.line == line)) return true;
  }
  return false;
}

std::string all_errors(const SceneResult& r) {
  std::string s;
  for (const auto& e : r.errors) s += e.to_string() + "\n";
  return s;
}

TEST(SceneParse, ReadsEveryPart) {
  const std::string text = R"(name: demo
ground: {grade_percent: 5, crossfall_percent: 2, roughness_m: 0.02}
bumps: [{x: 5, y: 0, radius_m: 1, height_m: 0.1}]
holes:
  - {kind: pothole, x: 10, y: 1, radius_m: 0.4, depth_m: 0.2}
  - {kind: ditch, from: [0, -6], to: [50, -6], width_m: 1.5, depth_m: 0.6}
road: [[[-10, -3], [60, -3], [60, 3], [-10, 3]]]
sidewalks: [{from: [-10, 4], to: [60, 4], width_m: 2, height_m: 0.15}]
grass: [{polygon: [[0, 8], [10, 8], [10, 12]], height_m: 0.4}]
obstacles:
  - {type: car, x: 15, y: -1.5, yaw_deg: 10}
  - {type: wall, from: [30, -3], to: [30, 3], height_m: 1.0}
  - {type: overhang, x: 20, y: 0, length_m: 1, width_m: 8, height_m: 0.5, bottom_m: 3.0}
  - {type: pedestrian, x: 8, y: 2, frames: [2, 2]}
trajectory: {speed_mps: 5, yaw_rate_dps: 2, sway_roll_deg: 1}
vehicle: {clearance_m: 2.0}
sensor: {mount: [1, 0, 1.9, 0, 2, 0], rpm: 600, dropout: 0.01}
)";
  const SceneResult r = parse_scene(text, "demo.yaml");
  ASSERT_TRUE(r.ok()) << all_errors(r);
  const Scene& s = r.scene;
  EXPECT_EQ(s.name, "demo");
  EXPECT_DOUBLE_EQ(s.ground.grade, 0.05);
  EXPECT_EQ(s.holes.size(), 2u);
  EXPECT_EQ(s.holes[1].kind, HoleKind::kDitch);
  EXPECT_EQ(s.road.size(), 1u);
  ASSERT_EQ(s.raised.size(), 1u);
  EXPECT_EQ(s.raised[0].polygon.size(), 4u);  // the strip became a rectangle
  EXPECT_EQ(s.shapes.size(), 5u);             // a car is two boxes
  EXPECT_EQ(s.shapes.back().first_frame, 2);
  EXPECT_DOUBLE_EQ(s.shapes[3].bottom_m, 3.0);
  EXPECT_NEAR(s.sensor.mount_pitch_rad, 2.0 * std::numbers::pi / 180, 1e-12);
  EXPECT_DOUBLE_EQ(s.sensor.mount_z_m, 1.9);
}

TEST(SceneParse, UnknownKeyNamesLineAndPath) {
  const SceneResult r = parse_scene("name: x\nground:\n  grade_percnt: 5\n", "f.yaml");
  EXPECT_TRUE(has_error(r, "ground.grade_percnt", "unknown key", 3)) << all_errors(r);
}

TEST(SceneParse, SlopeAbove20PercentRejected) {
  EXPECT_TRUE(has_error(parse_scene("name: x\nground: {grade_percent: 25}\n", "f"), "ground.grade_percent", "outside", 2));
  const SceneResult r = parse_scene("name: x\nground: {profile: [[0, 0], [10, 2.5]]}\n", "f");
  EXPECT_TRUE(has_error(r, "ground.profile[1]", "steeper than 20 %", 0)) << all_errors(r);
}

TEST(SceneParse, WrongTypesAndMissingKeys) {
  const std::string text = R"(name: x
obstacles:
  - {type: box, x: 1, y: 2, length_m: one, width_m: 1, height_m: 1}
  - {type: cylinder, x: 1, y: 2, radius_m: 0.2}
  - {type: tree, x: 1, y: 2}
holes: [{kind: crater, x: 0, y: 0, depth_m: 1}]
road: [[[0, 0], [1, 1]]]
)";
  const SceneResult r = parse_scene(text, "f");
  EXPECT_TRUE(has_error(r, "obstacles[0].length_m", "expected a number", 3)) << all_errors(r);
  EXPECT_TRUE(has_error(r, "obstacles[1].height_m", "required key missing", 0)) << all_errors(r);
  EXPECT_TRUE(has_error(r, "obstacles[2].type", "expected box", 5)) << all_errors(r);
  EXPECT_TRUE(has_error(r, "holes[0].kind", "pothole or ditch", 0)) << all_errors(r);
  EXPECT_TRUE(has_error(r, "road[0]", "at least 3 points", 0)) << all_errors(r);
}

TEST(SceneParse, SyntaxErrorAndMissingName) {
  const SceneResult bad = parse_scene("name: [unclosed\n", "f");
  ASSERT_FALSE(bad.ok());
  EXPECT_GE(bad.errors[0].line, 1);
  EXPECT_TRUE(has_error(parse_scene("ground: {}\n", "f"), "name", "required", 0));
  EXPECT_FALSE(load_scene_file("/nonexistent/scene.yaml").ok());
}

TEST(SceneLibrary, EveryShippedSceneParses) {
  const auto dir = drivable::test::source_dir() / "test" / "scenes";
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".yaml") continue;
    const SceneResult r = load_scene_file(entry.path().string());
    EXPECT_TRUE(r.ok()) << all_errors(r);
    EXPECT_EQ(r.scene.name, entry.path().stem().string()) << "scene name must match the file name";
    ++count;
  }
  EXPECT_GE(count, 12) << "issue 5 asks for at least 12 scenes";
}

}  // namespace
}  // namespace drivable::sim
