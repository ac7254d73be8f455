// Running the chain on two lanes allocates nothing once the stages, the frame and the lane exist: a counting global
// operator new sees every allocation of every thread while the runner processes scans.
#include <atomic>
#include <cstdlib>
#include <memory>
#include <new>

#include <gtest/gtest.h>

#include "pipeline/runtime/stage_lanes.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/stages/synthetic_scene.h"

namespace {

std::atomic<bool> g_counting{false};
std::atomic<uint64_t> g_allocations{0};

}  // namespace

#if defined(__SANITIZE_ADDRESS__)
#define DRIVABLE_LANE_ALLOC_HOOK 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DRIVABLE_LANE_ALLOC_HOOK 0
#endif
#endif
#ifndef DRIVABLE_LANE_ALLOC_HOOK
#define DRIVABLE_LANE_ALLOC_HOOK 1
#endif

#if DRIVABLE_LANE_ALLOC_HOOK
// AddressSanitizer owns operator new; there the test is skipped (runtime_alloc_test counts through its hook).
namespace {
void count_allocation() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace
#include "test/support/counting_operator_new.h"
#endif

namespace drivable::pipeline::runtime {
namespace {

TEST(LaneAllocation, NoOperatorNewWhileTheRunnerForks) {
  if (!DRIVABLE_LANE_ALLOC_HOOK) GTEST_SKIP() << "AddressSanitizer build: operator new is the sanitizer's";
  test::SceneParams p;
  p.cols = 512;
  const auto elevations = test::hdl64_like_elevations();
  const config::Config config = test::make_test_config(p);
  const auto geometry = test::make_test_geometry(elevations, p.cols);
  auto scene = std::make_unique<test::SceneFrame>();
  test::make_scene_frame(config, p, elevations, *scene);
  StageList stages = make_perception_stages(config, geometry);
  Lane lane;
  LaneRunner runner(stages, &lane, {geometry.rows, geometry.cols});
  ASSERT_TRUE(runner.forks());
  std::vector<int64_t> ns(stages.size(), 0);
  scene->frame.pose.valid = true;
  runner.run(scene->frame, ns);  // warm-up: first-scan paths of the stages
  g_counting.store(true);
  for (int k = 0; k < 3; ++k) {
    scene->frame.pose.x += 0.5;
    runner.run(scene->frame, ns);
  }
  g_counting.store(false);
  EXPECT_EQ(g_allocations.load(), 0u);
  EXPECT_GT(ns[static_cast<std::size_t>(runner.reachable_index())], 0);  // the lane did run the stage
}

}  // namespace
}  // namespace drivable::pipeline::runtime
