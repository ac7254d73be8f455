// Truth grid: each cell class follows from the scene's geometry (curbs, solids, holes, occlusion, reachability),
// and the truth files round-trip.
#include <gtest/gtest.h>

#include <filesystem>
#include <numbers>

#include "test/tools/sim/sim_test_models.h"
#include "tools/simcore/scene_yaml.h"
#include "tools/simcore/truth.h"
#include "test/support/temp_dir.h"

namespace drivable::sim {
namespace {

using pipeline::CellClass;

class TruthGridTest : public ::testing::Test {
 protected:
  // The truth grid of one VLP-16 rotation of a still vehicle.
  TruthGrid grid_for(const std::string& text, int frame = 0) {
    SceneResult r = parse_scene(text, "test");
    EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors[0].to_string());
    scene_ = r.scene;
    world_ = std::make_unique<World>(scene_);
    const auto model = test::vlp16_like();
    SweepOptions o;
    o.mount = mount_pose(scene_.sensor);
    o.range_sigma_m = 0.0;
    SensorSweep sweep(*world_, model, model.nominal, o);
    std::vector<Observation> observed;
    GroupSample g;
    for (int64_t n = sweep.first_group(frame); n < sweep.first_group(frame + 1); ++n) {
      sweep.simulate(n, g);
      add_observations(g, sweep.lasers(), static_cast<uint32_t>(n), observed);
    }
    return make_truth_grid(*world_, vehicle_pose(*world_, sweep.time_s(sweep.group_time_ns(sweep.first_group(frame)))),
                           observed, config::GridConfig{}, frame);
  }
  // True when a cell of class `k` lies within `radius` of vehicle-frame point (x, y).
  static bool any_within(const TruthGrid& g, double x, double y, double radius, CellClass k) {
    for (double dx = -radius; dx <= radius; dx += g.cell_m / 2) {
      for (double dy = -radius; dy <= radius; dy += g.cell_m / 2) {
        if (at(g, x + dx, y + dy) == k) return true;
      }
    }
    return false;
  }
  // Class of the cell holding vehicle-frame point (x, y).
  static CellClass at(const TruthGrid& g, double x, double y) {
    const int r = static_cast<int>(std::floor(x / g.cell_m)) + g.vehicle_row;
    const int c = static_cast<int>(std::floor(y / g.cell_m)) + g.vehicle_col;
    return static_cast<CellClass>(g.cls[static_cast<std::size_t>(r * g.cols + c)]);
  }
  Scene scene_;
  std::unique_ptr<World> world_;
};

constexpr const char* kStreet = R"(name: street
offroad_drivable: false
road: [{from: [-60, 0], to: [110, 0], width_m: 7}]
sidewalks: [{from: [-60, 4.5], to: [110, 4.5], width_m: 2, height_m: 0.15}]
obstacles:
  - {type: pole, x: 12, y: -2}
  - {type: wall, from: [20, -3.5], to: [20, -1.5], height_m: 4, thickness_m: 0.3}
  - {type: overhang, x: 10.5, y: 2, length_m: 1, width_m: 3, height_m: 0.5, bottom_m: 3.0}
  - {type: box, x: 13, y: 2, length_m: 0.6, width_m: 3, height_m: 0.9, frames: [1, 1]}
trajectory: {speed_mps: 0}
)";

TEST_F(TruthGridTest, ClassesFollowTheGeometry) {
  const TruthGrid g = grid_for(kStreet);
  EXPECT_EQ(at(g, 10.1, -1.1), CellClass::kDrivable);           // open road ahead, between two rings
  EXPECT_EQ(at(g, 10.1, 4.5), CellClass::kGroundNotDrivable);    // sidewalk behind the curb
  EXPECT_TRUE(any_within(g, 12.0, -2.0, 0.3, CellClass::kObstacle));  // pole
  EXPECT_EQ(at(g, 24.0, -2.5), CellClass::kUnknown);             // in the wall's shadow
  EXPECT_EQ(at(g, 10.5, 2.1), CellClass::kDrivable);             // under the overhang (bottom 3 m > 2.2 m clearance)
  EXPECT_FALSE(any_within(g, 13.0, 2.0, 0.4, CellClass::kObstacle));  // the box exists in frame 1 only
  EXPECT_EQ(at(g, 0.5, 0.1), CellClass::kUnknown);               // under the sensor: below the lowest beam
  EXPECT_EQ(at(g, -10.1, -6.0), CellClass::kGroundNotDrivable);  // terrain off the road, off-road not drivable
  EXPECT_EQ(at(g, 60.1, 0.1), CellClass::kUnknown);              // between the -3 and -1 deg rings: not seen
}

TEST_F(TruthGridTest, TransientObstacleAndBlockedRoad) {
  const TruthGrid g1 = grid_for(kStreet, 1);
  EXPECT_TRUE(any_within(g1, 12.7, 2.0, 0.4, CellClass::kObstacle));
  const TruthGrid blocked = grid_for(R"(name: blocked
offroad_drivable: false
road: [{from: [-60, 0], to: [110, 0], width_m: 7}]
obstacles: [{type: box, x: 15, y: 0, length_m: 0.6, width_m: 7.2, height_m: 0.8}]
trajectory: {speed_mps: 0}
)");
  EXPECT_EQ(at(blocked, 10.1, 0.1), CellClass::kDrivable);
  EXPECT_TRUE(any_within(blocked, 14.7, 0.0, 0.3, CellClass::kObstacle));
  // Behind the 0.8 m barrier the -3 deg ring (34.3 m) reaches the road, which cannot be reached.
  EXPECT_TRUE(any_within(blocked, 34.35, 0.0, 0.3, CellClass::kGroundNotDrivable));
  EXPECT_FALSE(any_within(blocked, 34.35, 0.0, 0.3, CellClass::kDrivable));
}

TEST_F(TruthGridTest, HolesAndOpenGround) {
  const TruthGrid g = grid_for(R"(name: open
offroad_drivable: true
holes: [{kind: pothole, x: 10, y: 0, radius_m: 0.8, depth_m: 0.3}]
trajectory: {speed_mps: 0}
)");
  EXPECT_TRUE(any_within(g, 10.8, 0.0, 0.3, CellClass::kObstacle));  // the lit far wall of the hole
  EXPECT_EQ(at(g, 10.0, 3.0), CellClass::kDrivable);  // open ground, no road, reachable
  EXPECT_EQ(at(g, 10.0, -6.0), CellClass::kDrivable);
}

TEST(TruthFiles, RoundTrip) {
  const drivable::test::TempDir temp("drivable-truth-test");
  const auto& dir = temp.path();
  std::filesystem::create_directories(dir / "truth");
  std::vector<TruthPoint> pts = {{3, 7, 1, 0, 12.5f, 4.25f}, {9, 0, 3, 0, 359.9f, 80.0f}};
  write_points(scan_file(dir.string(), "points", 4), pts, 16);
  std::vector<TruthPoint> back;
  std::string err;
  ASSERT_TRUE(read_points(scan_file(dir.string(), "points", 4), back, err)) << err;
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].label, 3);
  EXPECT_FLOAT_EQ(back[0].range_m, 4.25f);
  TruthGrid g{3, 2, 0.5f, 1, 1, {0, 1, 2, 3, 1, 0}};
  write_grid(scan_file(dir.string(), "grid", 0), g);
  TruthGrid gb;
  ASSERT_TRUE(read_grid(scan_file(dir.string(), "grid", 0), gb, err)) << err;
  EXPECT_EQ(gb.cls, g.cls);
  EXPECT_EQ(gb.rows, 3);
  EXPECT_FLOAT_EQ(gb.cell_m, 0.5f);
  EXPECT_FALSE(read_grid(scan_file(dir.string(), "points", 4), gb, err));  // wrong magic
}

}  // namespace
}  // namespace drivable::sim
