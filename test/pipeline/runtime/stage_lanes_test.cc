// The second lane: hand-off and wait, and the runner that puts road and reachable side by side without changing a
// bit of what the chain computes.
#include "pipeline/runtime/stage_lanes.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "pipeline/stages/perception.h"
#include "test/pipeline/runtime/perception_hash.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace drivable::pipeline::runtime {
namespace {

struct Probe {
  std::thread::id ran_on;
  int runs = 0;  // plain int: wait() must make the lane's writes visible
};

void probe_task(void* context) noexcept {
  auto& p = *static_cast<Probe*>(context);
  p.ran_on = std::this_thread::get_id();
  ++p.runs;
}

TEST(Lane, RunsAPostedTaskOnItsOwnThread) {
  Lane lane;
  Probe p;
  lane.post(LaneTask{&probe_task, &p});
  lane.wait();
  EXPECT_EQ(p.runs, 1);
  EXPECT_NE(p.ran_on, std::this_thread::get_id());
  EXPECT_EQ(p.ran_on, lane.thread().get_id());
}

TEST(Lane, WaitSeesEveryTaskFinishedAcrossManyHandOffs) {
  Lane lane;
  Probe p;
  for (int k = 1; k <= 2000; ++k) {
    lane.post(LaneTask{&probe_task, &p});
    lane.wait();
    ASSERT_EQ(p.runs, k);
  }
}

struct SlowProbe {
  int value = 0;
};

void slow_task(void* context) noexcept {
  // Longer than the poster's spin, so the poster has to sleep on the doorbell and be woken.
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  static_cast<SlowProbe*>(context)->value = 42;
}

TEST(Lane, WaitSleepsUntilALongTaskEnds) {
  Lane lane;
  SlowProbe p;
  lane.post(LaneTask{&slow_task, &p});
  lane.wait();
  EXPECT_EQ(p.value, 42);
}

// A stage that only records that it ran.
class Recorder final : public Stage {
 public:
  Recorder(std::string name, std::vector<std::string>& log) : name_(std::move(name)), log_(log) {}
  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  void process(Frame& frame) noexcept override {
    (void)frame;
    log_.push_back(name_);
  }

 private:
  std::string name_;
  std::vector<std::string>& log_;
};

TEST(LaneRunner, RunsInListOrderWhenReachableDoesNotFollowRoad) {
  std::vector<std::string> log;
  log.reserve(8);
  StageList stages;
  for (const char* n : {"ground", "road", "fusion", "reachable"}) stages.push_back(std::make_unique<Recorder>(n, log));
  Lane lane;
  const config::Config config;
  LaneRunner runner(stages, &lane, {});
  EXPECT_FALSE(runner.forks());
  Frame frame;
  runner.run(frame, {});
  EXPECT_EQ(log, (std::vector<std::string>{"ground", "road", "fusion", "reachable"}));
}

struct Scene {
  test::SceneParams p;
  std::vector<float> elevations = test::hdl64_like_elevations();
  config::Config config;
  drivers::ImageGeometry geometry;
  std::unique_ptr<test::SceneFrame> scene = std::make_unique<test::SceneFrame>();
  Scene(int cols, bool vehicle_frame) {
    p.cols = cols;
    p.vehicle_frame = vehicle_frame;
    config = test::make_test_config(p);
    geometry = test::make_test_geometry(elevations, cols);
    test::make_scene_frame(config, p, elevations, *scene);
  }
};

TEST(LaneRunner, FindsRoadAndReachableOfTheChainByName) {
  Scene s(512, true);
  StageList stages = make_perception_stages(s.config, s.geometry);
  Lane lane;
  LaneRunner with_lane(stages, &lane, {s.geometry.rows, s.geometry.cols});
  EXPECT_TRUE(with_lane.forks());
  EXPECT_EQ(stages[static_cast<std::size_t>(with_lane.road_index())]->name(), "road");
  EXPECT_EQ(stages[static_cast<std::size_t>(with_lane.reachable_index())]->name(), "reachable");
  LaneRunner without_lane(stages, nullptr, {s.geometry.rows, s.geometry.cols});
  EXPECT_FALSE(without_lane.forks());
}

// Runs several scans of a moving vehicle (fusion keeps state) through the serial chain and through the two-lane
// runner, each with its own stages and frame; every buffer must match after every scan.
void expect_same_as_serial(Scene& s, int frame_cols, bool expect_drivable = true) {
  StageList serial_stages = make_perception_stages(s.config, s.geometry);
  StageList lane_stages = make_perception_stages(s.config, s.geometry);
  Lane lane;
  LaneRunner runner(lane_stages, &lane, {s.geometry.rows, s.geometry.cols});
  ASSERT_TRUE(runner.forks());
  auto serial_frame = std::make_unique<test::SceneFrame>();
  auto lane_frame = std::make_unique<test::SceneFrame>();
  test::SceneParams p = s.p;
  p.cols = frame_cols;
  std::vector<int64_t> ns(lane_stages.size(), -1);
  for (int k = 0; k < 3; ++k) {
    p.vehicle_x = 1.5f * static_cast<float>(k);
    for (auto* f : {serial_frame.get(), lane_frame.get()}) {
      test::make_scene_frame(s.config, p, s.elevations, *f);
      f->frame.pose.valid = true;
      f->frame.pose.x = p.vehicle_x;
    }
    run_stages(serial_stages, serial_frame->frame);
    runner.run(lane_frame->frame, ns);
    const auto want = test::perception_hashes(serial_frame->frame);
    const auto got = test::perception_hashes(lane_frame->frame);
    for (const auto& [name, hash] : want) EXPECT_EQ(got.at(name), hash) << name << " differs after scan " << k;
  }
  long drivable = 0, steps = 0;
  for (uint8_t c : lane_frame->frame.perception.drivable) drivable += c != 0;
  for (uint8_t c : lane_frame->frame.perception.step_cell) steps += c != 0;
  if (expect_drivable) {
    EXPECT_GT(drivable, 1000);  // the comparison covered a real result, not two empty grids
  }
  EXPECT_GT(steps, 100);  // the kerbs: step_cell, which road and reachable share, was not trivially empty
  for (std::size_t k = 0; k < ns.size(); ++k) EXPECT_GT(ns[k], 0) << lane_stages[k]->name();
}

TEST(LaneRunner, TwoLanesComputeTheSerialResultBitForBit) {
  Scene s(1024, true);
  expect_same_as_serial(s, 1024);
}

TEST(LaneRunner, TwoLanesComputeTheSerialResultInTheSensorFrame) {
  Scene s(1024, false);  // the mount stage estimates and levels
  expect_same_as_serial(s, 1024);
}

TEST(LaneRunner, AnImageOfAnotherSizeRunsLikeTheSerialChain) {
  // The road stage skips images it was not built for, E11 filter included; the runner must then not apply it.
  Scene s(512, true);
  expect_same_as_serial(s, 1024, false);  // no road then, and the fusion needs one for a first drivable area
}

}  // namespace
}  // namespace drivable::pipeline::runtime
