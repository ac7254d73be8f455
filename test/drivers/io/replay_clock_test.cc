// ReplayClock with a fake host clock: when each packet is released, not how fast the machine is.
#include <gtest/gtest.h>

#include <atomic>
#include <vector>

#include "drivers/common/replay_clock.h"

namespace drivable::drivers {
namespace {

using namespace std::chrono_literals;

// Time moves only when the pacer sleeps; every sleep target is recorded.
class FakeClock final : public PacingClock {
 public:
  int64_t now_ns() noexcept override { return now; }
  void sleep_until_ns(int64_t t) noexcept override {
    sleeps.push_back(t);
    if (t > now) now = t;
    if (stop_after_sleeps > 0 && static_cast<int>(sleeps.size()) >= stop_after_sleeps) stop->store(true);
  }
  int64_t now = 1'000'000;
  std::vector<int64_t> sleeps;
  int stop_after_sleeps = 0;
  std::atomic<bool>* stop = nullptr;
};

ReplayOptions options(double speed) {
  ReplayOptions o;
  o.speed = speed;
  o.stop_poll = 10s;  // one sleep per packet in these tests unless said otherwise
  return o;
}

TEST(ReplayClock, AsFastAsPossibleNeverSleeps) {
  FakeClock c;
  ReplayClock pacer(options(0.0), &c);
  EXPECT_FALSE(pacer.paced());
  for (int64_t t : {0LL, 5'000'000'000LL, 9'000'000'000LL}) EXPECT_TRUE(pacer.wait_for(t));
  EXPECT_TRUE(c.sleeps.empty());
}

TEST(ReplayClock, RecordedPaceReleasesAtCaptureOffsets) {
  FakeClock c;
  ReplayClock pacer(options(1.0), &c);
  const int64_t t0 = 1'600'000'000'000'000'000LL;
  EXPECT_TRUE(pacer.wait_for(t0));  // anchors: host 1 ms <-> capture t0
  EXPECT_TRUE(pacer.wait_for(t0 + 553'000));
  EXPECT_TRUE(pacer.wait_for(t0 + 1'106'000));
  ASSERT_EQ(c.sleeps.size(), 2u);
  EXPECT_EQ(c.sleeps[0], 1'000'000 + 553'000);
  EXPECT_EQ(c.sleeps[1], 1'000'000 + 1'106'000);
}

TEST(ReplayClock, SpeedFactorScalesTheWait) {
  FakeClock c;
  ReplayClock pacer(options(4.0), &c);
  EXPECT_TRUE(pacer.wait_for(0));
  EXPECT_TRUE(pacer.wait_for(100'000'000));  // 100 ms of capture at x4 = 25 ms of host time
  ASSERT_EQ(c.sleeps.size(), 1u);
  EXPECT_EQ(c.sleeps[0], 1'000'000 + 25'000'000);
}

TEST(ReplayClock, LateAndBackwardPacketsGoAtOnce) {
  FakeClock c;
  ReplayClock pacer(options(1.0), &c);
  EXPECT_TRUE(pacer.wait_for(0));
  c.now += 50'000'000;                       // the consumer was slow: host is 50 ms in
  EXPECT_TRUE(pacer.wait_for(10'000'000));   // due at 10 ms: already late
  EXPECT_TRUE(pacer.wait_for(5'000'000));    // capture time ran backwards
  EXPECT_TRUE(c.sleeps.empty());
}

TEST(ReplayClock, LongGapsAreShortenedToMaxGap) {
  FakeClock c;
  ReplayOptions o = options(1.0);
  o.max_gap = 1s;
  ReplayClock pacer(o, &c);
  EXPECT_TRUE(pacer.wait_for(0));
  EXPECT_TRUE(pacer.wait_for(3'600'000'000'000LL));  // an hour later in the capture
  ASSERT_EQ(c.sleeps.size(), 1u);
  EXPECT_EQ(c.sleeps[0], 1'000'000 + 1'000'000'000);
  EXPECT_EQ(pacer.gaps_shortened(), 1u);
  EXPECT_TRUE(pacer.wait_for(3'600'000'000'000LL + 2'000'000));  // spacing after the gap is kept
  EXPECT_EQ(c.sleeps.back(), 1'000'000 + 1'000'000'000 + 2'000'000);
}

TEST(ReplayClock, StopFlagEndsAWaitInSlices) {
  FakeClock c;
  std::atomic<bool> stop{false};
  c.stop = &stop;
  c.stop_after_sleeps = 3;
  ReplayOptions o = options(1.0);
  o.stop_poll = 100ms;
  ReplayClock pacer(o, &c);
  EXPECT_TRUE(pacer.wait_for(0, &stop));
  EXPECT_FALSE(pacer.wait_for(1'000'000'000, &stop));  // 1 s wait, stopped after three 100 ms slices
  ASSERT_EQ(c.sleeps.size(), 3u);
  EXPECT_EQ(c.sleeps[0], 1'000'000 + 100'000'000);
  EXPECT_EQ(c.sleeps[2], 1'000'000 + 300'000'000);
}

TEST(ReplayClock, ResetReanchors) {
  FakeClock c;
  ReplayClock pacer(options(1.0), &c);
  EXPECT_TRUE(pacer.wait_for(5'000'000'000LL));
  pacer.reset();
  c.now = 7'000'000;
  EXPECT_TRUE(pacer.wait_for(0));  // new anchor: no wait although capture time went back 5 s
  EXPECT_TRUE(pacer.wait_for(1'000'000));
  ASSERT_EQ(c.sleeps.size(), 1u);
  EXPECT_EQ(c.sleeps[0], 8'000'000);
}

}  // namespace
}  // namespace drivable::drivers
