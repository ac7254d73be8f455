// Pool, rings and the drop-oldest policy without threads.
#include <array>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/runtime/drop_policy.h"
#include "pipeline/runtime/frame_pool.h"

namespace drivable::pipeline::runtime {
namespace {

config::Config small_config() {
  config::Config c;
  c.grid.rows = 20;
  c.grid.cols = 10;
  c.grid.vehicle_row = 5;
  c.grid.vehicle_col = 5;
  return c;
}

TEST(FramePool, HandsOutEveryFrameOnceThenNothing) {
  FramePool pool(small_config(), {16, 100, 1}, 3, 2);
  std::vector<Frame*> taken;
  for (int k = 0; k < 3; ++k) {
    Frame* f = pool.acquire();
    ASSERT_NE(f, nullptr);
    EXPECT_TRUE(pool.owns(f));
    EXPECT_EQ(f->scan.image.rows, 16);
    EXPECT_EQ(f->scan.image.range_m.size(), 1600u);
    EXPECT_EQ(f->grid.cls.size(), 200u);
    EXPECT_EQ(pool.frame_of(&f->scan), f);
    for (Frame* g : taken) EXPECT_NE(g, f);
    taken.push_back(f);
  }
  EXPECT_EQ(pool.acquire(), nullptr);
  EXPECT_EQ(pool.available(), 0u);
  EXPECT_TRUE(pool.release(taken[1]));
  EXPECT_EQ(pool.acquire(), taken[1]);
  Frame foreign;
  EXPECT_FALSE(pool.owns(&foreign));
  EXPECT_EQ(pool.frame_of(&foreign.scan), nullptr);
}

TEST(FramePool, RingsKeepOrder) {
  FrameRing ring(4);
  std::array<Frame, 5> frames;
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(ring.push(&frames[static_cast<std::size_t>(k)]));
  EXPECT_FALSE(ring.push(&frames[4]));  // fixed capacity: a full ring refuses, it never grows
  for (int k = 0; k < 4; ++k) {
    Frame* f = nullptr;
    ASSERT_TRUE(ring.pop(f));
    EXPECT_EQ(f, &frames[static_cast<std::size_t>(k)]);
  }
}

std::vector<bool> keep_of(DropPolicy p, std::vector<uint32_t> sensors, std::size_t* dropped = nullptr) {
  std::unique_ptr<bool[]> keep(new bool[sensors.size()]);
  const std::size_t d = select_scans(p, sensors, std::span<bool>(keep.get(), sensors.size()));
  if (dropped != nullptr) *dropped = d;
  return std::vector<bool>(keep.get(), keep.get() + sensors.size());
}

TEST(DropPolicy, KeepsOnlyTheNewestScanPerSensor) {
  std::size_t dropped = 0;
  EXPECT_EQ(keep_of(DropPolicy::kDropOldest, {0, 0, 0}, &dropped), (std::vector<bool>{false, false, true}));
  EXPECT_EQ(dropped, 2u);
  EXPECT_EQ(keep_of(DropPolicy::kDropOldest, {0, 1, 0, 1, 2}, &dropped),
            (std::vector<bool>{false, false, true, true, true}));
  EXPECT_EQ(dropped, 2u);
  EXPECT_EQ(keep_of(DropPolicy::kDropOldest, {3}, &dropped), (std::vector<bool>{true}));
  EXPECT_EQ(dropped, 0u);
}

TEST(DropPolicy, KeepAllNeverDrops) {
  std::size_t dropped = 1;
  EXPECT_EQ(keep_of(DropPolicy::kKeepAll, {0, 0, 1, 0}, &dropped), (std::vector<bool>{true, true, true, true}));
  EXPECT_EQ(dropped, 0u);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
