// Encoder -> datagrams -> receiver: round trips, frame size on a road scene, and every way a datagram stream goes
// wrong (loss, duplication, reordering, corruption, garbage).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/output/cell_codec.h"
#include "pipeline/output/grid_encoder.h"
#include "pipeline/output/grid_receiver.h"
#include "test/pipeline/output/road_scene.h"
#include "test/support/test_paths.h"
#include <fstream>
#include <iterator>

namespace drivable::pipeline::output {
namespace {

using Datagrams = std::vector<std::vector<uint8_t>>;

struct Fixture {
  config::GridConfig grid_config;
  OutputGrid grid;
  GridEncoderOptions options;
  explicit Fixture(bool layers = true, int max_datagram = 1472) {
    grid.allocate(grid_config);
    options.max_datagram_bytes = max_datagram;
    options.height_layer = layers;
    options.confidence_layer = layers;
  }
};

Datagrams copy_datagrams(const GridEncoder& e) {
  Datagrams out;
  for (std::size_t i = 0; i < e.datagram_count(); ++i) {
    const auto d = e.datagram(i);
    out.emplace_back(d.begin(), d.end());
  }
  return out;
}

GridFrameMeta meta_for(uint64_t seq) {
  GridFrameMeta m;
  m.sequence = seq;
  m.scan_time_ns = 1'700'000'000'000'000'000 + static_cast<int64_t>(seq) * 100'000'000;
  m.sensor_set = 0b101;
  m.pose.valid = true;
  m.pose.x = 12.5;
  m.pose.yaw = 0.25;
  return m;
}

int feed(GridReceiver& rx, const Datagrams& ds) {
  int frames = 0;
  for (const auto& d : ds) frames += rx.accept(d) == ReceiveStatus::kFrameComplete ? 1 : 0;
  return frames;
}

TEST(GridStream, RoadSceneRoundTripsWithLayers) {
  Fixture f;
  test::make_road_scene(f.grid, 1);
  GridEncoder enc(f.grid_config, f.options);
  ASSERT_EQ(enc.encode(f.grid, meta_for(42)), EncodeStatus::kOk);
  ASSERT_GT(enc.datagram_count(), 1u);
  for (std::size_t i = 0; i < enc.datagram_count(); ++i) EXPECT_LE(enc.datagram(i).size(), 1472u);

  GridReceiver rx;
  ASSERT_EQ(feed(rx, copy_datagrams(enc)), 1);
  const GridFrame& fr = rx.frame();
  EXPECT_EQ(fr.header.sequence, 42u);
  EXPECT_EQ(fr.header.scan_time_ns, meta_for(42).scan_time_ns);
  EXPECT_EQ(fr.header.sensor_set, 0b101u);
  EXPECT_EQ(fr.header.rows, 750);
  EXPECT_EQ(fr.header.cols, 500);
  EXPECT_FLOAT_EQ(fr.header.cell_m, 0.2f);
  EXPECT_EQ(fr.header.vehicle_row, 250);
  EXPECT_TRUE(fr.header.flags & kFlagPoseValid);
  EXPECT_DOUBLE_EQ(fr.header.pose_x, 12.5);
  EXPECT_DOUBLE_EQ(fr.header.pose_yaw, 0.25);
  EXPECT_EQ(fr.fragments, enc.datagram_count());
  ASSERT_EQ(fr.cls.size(), f.grid.cls.size());
  EXPECT_TRUE(std::equal(fr.cls.begin(), fr.cls.end(), f.grid.cls.begin()));
  ASSERT_EQ(fr.height_m.size(), f.grid.cls.size());
  ASSERT_EQ(fr.confidence.size(), f.grid.cls.size());
  for (std::size_t i = 0; i < f.grid.cls.size(); i += 101) {
    if (f.grid.cls[i] == 0) continue;
    EXPECT_NEAR(fr.height_m[i], f.grid.height_m[i], 0.006f);
    EXPECT_NEAR(fr.confidence[i], f.grid.confidence[i], 0.002f);
  }
}

TEST(GridStream, RoadSceneClassesFitTenKilobytes) {
  // Size aim of the issue: a 500 x 750 grid at 20 cm of a road scene in <= 10 KB per frame (classes only).
  Fixture f(false);
  GridEncoder enc(f.grid_config, f.options);
  std::size_t worst = 0;
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    test::make_road_scene(f.grid, seed);
    ASSERT_EQ(enc.encode(f.grid, meta_for(seed)), EncodeStatus::kOk);
    EXPECT_EQ(enc.header().encoding, CellEncoding::kRun);
    worst = std::max(worst, enc.datagram_bytes_total());
  }
  std::printf("road scene, classes only: worst of 5 = %zu bytes on the wire\n", worst);
  EXPECT_LE(worst, 10'000u);
}

TEST(GridStream, NoiseFallsBackToPackedTwoBits) {
  Fixture f(false);
  std::mt19937 rng(3);
  for (auto& c : f.grid.cls) c = static_cast<uint8_t>(rng() % 4);
  GridEncoder enc(f.grid_config, f.options);
  ASSERT_EQ(enc.encode(f.grid, meta_for(1)), EncodeStatus::kOk);
  EXPECT_EQ(enc.header().encoding, CellEncoding::kPacked2);
  EXPECT_EQ(enc.header().class_bytes, packed2_bytes(f.grid.cls.size()));
  GridReceiver rx;
  ASSERT_EQ(feed(rx, copy_datagrams(enc)), 1);
  EXPECT_TRUE(std::equal(rx.frame().cls.begin(), rx.frame().cls.end(), f.grid.cls.begin()));
}

TEST(GridStream, WrongGridSizeIsAStatus) {
  Fixture f(false);
  GridEncoder enc(f.grid_config, f.options);
  OutputGrid other;
  config::GridConfig small;
  small.rows = 10;
  small.cols = 10;
  small.vehicle_row = small.vehicle_col = 5;
  other.allocate(small);
  EXPECT_EQ(enc.encode(other, meta_for(0)), EncodeStatus::kGridMismatch);
}

class Stream : public ::testing::Test {
 protected:
  void SetUp() override {
    test::make_road_scene(f_.grid, 9);
    GridEncoder enc(f_.grid_config, f_.options);
    for (uint64_t s = 0; s < 4; ++s) {
      // Different content per frame so that a mix-up between frames shows.
      f_.grid.cls[static_cast<std::size_t>(s)] = static_cast<uint8_t>(s % 4);
      ASSERT_EQ(enc.encode(f_.grid, meta_for(100 + s)), EncodeStatus::kOk);
      frames_.push_back(copy_datagrams(enc));
      ASSERT_GE(frames_.back().size(), 3u);
    }
  }
  Fixture f_{true, 600};
  std::vector<Datagrams> frames_;
};

TEST_F(Stream, ReorderedFragmentsReassemble) {
  GridReceiver rx;
  std::mt19937 rng(17);
  for (std::size_t k = 0; k < frames_.size(); ++k) {
    auto ds = frames_[k];
    std::shuffle(ds.begin(), ds.end(), rng);
    ASSERT_EQ(feed(rx, ds), 1) << k;
    EXPECT_EQ(rx.frame().header.sequence, 100 + k);
    EXPECT_EQ(rx.frame().cls[k], k % 4);
  }
  EXPECT_EQ(rx.counters().frames, 4u);
  EXPECT_EQ(rx.counters().frames_incomplete, 0u);
}

TEST_F(Stream, InterleavedFramesReassemble) {
  GridReceiver rx;
  Datagrams mixed;
  const auto& a = frames_[0];
  const auto& b = frames_[1];
  for (std::size_t i = 0; i < std::max(a.size(), b.size()); ++i) {
    if (i < a.size()) mixed.push_back(a[i]);
    if (i < b.size()) mixed.push_back(b[i]);
  }
  EXPECT_EQ(feed(rx, mixed), 2);
}

TEST_F(Stream, DuplicatesAreCountedAndDeliveredOnce) {
  GridReceiver rx;
  Datagrams ds;
  for (const auto& d : frames_[0]) {
    ds.push_back(d);
    ds.push_back(d);
  }
  EXPECT_EQ(feed(rx, ds), 1);
  EXPECT_EQ(rx.counters().duplicate_datagrams, frames_[0].size());
  // The whole frame again, after it was delivered.
  EXPECT_EQ(feed(rx, frames_[0]), 0);
  EXPECT_EQ(rx.counters().duplicate_datagrams, 2 * frames_[0].size());
}

TEST_F(Stream, MissingFragmentDropsOnlyThatFrame) {
  GridReceiver rx;
  auto lossy = frames_[0];
  lossy.erase(lossy.begin() + 1);
  EXPECT_EQ(feed(rx, lossy), 0);
  EXPECT_EQ(feed(rx, frames_[1]), 1);
  EXPECT_EQ(rx.frame().header.sequence, 101u);
  EXPECT_EQ(rx.counters().frames_incomplete, 1u);  // released when a newer frame was delivered
  rx.flush();
  EXPECT_EQ(rx.counters().frames_incomplete, 1u);
}

TEST_F(Stream, FlushCountsAFrameInProgress) {
  GridReceiver rx;
  auto part = frames_[2];
  part.pop_back();
  EXPECT_EQ(feed(rx, part), 0);
  rx.flush();
  EXPECT_EQ(rx.counters().frames_incomplete, 1u);
}

TEST_F(Stream, OlderFrameAfterANewerOneIsLate) {
  GridReceiver rx;
  EXPECT_EQ(feed(rx, frames_[1]), 1);
  EXPECT_EQ(feed(rx, frames_[0]), 0);
  EXPECT_EQ(rx.counters().late_datagrams, frames_[0].size());
  EXPECT_EQ(feed(rx, frames_[2]), 1);
}

TEST_F(Stream, CorruptPayloadByteFailsTheCrc) {
  GridReceiver rx;
  auto bad = frames_[0];
  bad[1][kDatagramHeaderBytes + 17] ^= 0x40;
  EXPECT_EQ(feed(rx, bad), 0);
  EXPECT_EQ(rx.counters().frames_corrupt, 1u);
  EXPECT_EQ(feed(rx, frames_[1]), 1);
}

TEST_F(Stream, InconsistentFragmentHeaderIsRejected) {
  GridReceiver rx;
  auto bad = frames_[0];
  le::put_u32(bad[1].data() + 12, le::get_u32(bad[1].data() + 12) + 1);  // frame_bytes disagrees
  EXPECT_EQ(rx.accept(bad[0]), ReceiveStatus::kStored);
  EXPECT_EQ(rx.accept(bad[1]), ReceiveStatus::kBadDatagram);
}

TEST_F(Stream, GarbageNeverDeliversAFrame) {
  GridReceiver rx;
  std::mt19937 rng(99);
  for (int k = 0; k < 2000; ++k) {
    std::vector<uint8_t> junk(rng() % 1500);
    for (auto& b : junk) b = static_cast<uint8_t>(rng());
    if (k % 3 == 0 && junk.size() >= kDatagramHeaderBytes) {  // valid-looking header, random fields
      le::put_u32(junk.data(), kDatagramMagic);
      le::put_u16(junk.data() + 4, kProtocolVersion);
      le::put_u16(junk.data() + 6, kDatagramHeaderBytes);
    }
    EXPECT_NE(rx.accept(junk), ReceiveStatus::kFrameComplete);
  }
  EXPECT_EQ(rx.counters().frames, 0u);
  EXPECT_GT(rx.counters().bad_datagrams, 0u);
  EXPECT_EQ(feed(rx, frames_[3]), 1);  // still works afterwards
}

TEST_F(Stream, TooLargeFrameIsCounted) {
  ReceiverOptions small;
  small.max_frame_bytes = 1000;
  GridReceiver rx(small);
  EXPECT_EQ(rx.accept(frames_[0][0]), ReceiveStatus::kTooLarge);
  EXPECT_EQ(rx.counters().frames_too_large, 1u);
}

// The fuzz corpus was written by an independent Python implementation of docs/grid-protocol.md (CRC-32C, header
// layout, run tokens, packed2, confidence layer): the C++ receiver must agree with it.
ReceiverCounters replay_corpus(const char* name, int& frames) {
  const auto path = test::source_dir() / "test/fuzz/corpus/grid_receiver_fuzz" / name;
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(bytes.empty()) << path;
  GridReceiver rx;
  frames = 0;
  for (std::size_t pos = 0; pos + 2 <= bytes.size();) {
    const std::size_t n = bytes[pos] | (bytes[pos + 1] << 8);
    pos += 2;
    if (rx.accept(std::span(bytes.data() + pos, std::min(n, bytes.size() - pos))) == ReceiveStatus::kFrameComplete) {
      ++frames;
      EXPECT_EQ(rx.frame().header.rows, 12);
      EXPECT_EQ(rx.frame().header.cols, 10);
      EXPECT_EQ(rx.frame().cls[55] == 2 || rx.frame().cls[120 - 1 - 55] == 2, true);
      EXPECT_DOUBLE_EQ(rx.frame().header.pose_yaw, 0.5);
    }
    pos += n;
  }
  return rx.counters();
}

TEST(IndependentWriter, PythonFramesDecode) {
  int frames = 0;
  replay_corpus("run_two_frames", frames);
  EXPECT_EQ(frames, 2);
  const auto c = replay_corpus("packed_confidence_reordered", frames);
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(c.duplicate_datagrams, 1u);
  const auto bad = replay_corpus("corrupt_fragment", frames);
  EXPECT_EQ(frames, 0);
  EXPECT_EQ(bad.frames_corrupt, 1u);
}

}  // namespace
}  // namespace drivable::pipeline::output
