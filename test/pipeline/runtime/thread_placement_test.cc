// Default placement of the pipeline threads, the perception lane among them (docs/runtime.md, "Thread placement").
#include "pipeline/runtime/thread_placement.h"

#include <gtest/gtest.h>

#include <thread>

namespace drivable::pipeline::runtime {
namespace {

int wrapped(int core) {
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  return cpus > 0 ? core % cpus : core;
}

TEST(ThreadPlacement, PerceptionLaneDefaultsToTheIngestCoreAtPerceptionPriority) {
  const config::RuntimeConfig none;
  const config::StageThread lane = placement_for(none, "perception-lane");
  const config::StageThread ingest = placement_for(none, "ingest");
  const config::StageThread perception = placement_for(none, "perception");
  EXPECT_EQ(lane.name, "perception-lane");
  EXPECT_EQ(lane.core, wrapped(0));
  EXPECT_EQ(lane.core, ingest.core);
  if (wrapped(1) != wrapped(0)) {
    EXPECT_NE(lane.core, perception.core);  // two CPUs or more: the lane beside perception
  }
  EXPECT_EQ(lane.priority, perception.priority);
  EXPECT_LT(lane.priority, ingest.priority);  // packet reception comes first on the shared core
}

TEST(ThreadPlacement, AListedThreadKeepsItsValues) {
  config::RuntimeConfig r;
  r.threads = {{"perception-lane", 1, 7}};
  const config::StageThread lane = placement_for(r, "perception-lane");
  EXPECT_EQ(lane.core, 1);
  EXPECT_EQ(lane.priority, 7);
}

TEST(ThreadPlacement, AnUnknownThreadIsNeitherPinnedNorRealtime) {
  const config::StageThread t = placement_for(config::RuntimeConfig{}, "someone-else");
  EXPECT_EQ(t.core, -1);
  EXPECT_EQ(t.priority, 0);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
