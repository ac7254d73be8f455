// Road and reachable side by side on simulated rotations of real scenes: every perception buffer after every scan
// must equal the serial chain's, bit for bit (the synthetic scene is in stage_lanes_test.cc).
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "pipeline/runtime/stage_lanes.h"
#include "pipeline/stages/perception.h"
#include "test/pipeline/runtime/perception_hash.h"
#include "test/pipeline/stages/sim_scan_sequence.h"

namespace drivable::pipeline::runtime {
namespace {

void expect_lanes_match_serial(const test::SimScanSequence& seq) {
  ASSERT_GE(seq.scans.size(), 2u);
  StageList serial_stages = make_perception_stages(seq.config, seq.geometry);
  StageList lane_stages = make_perception_stages(seq.config, seq.geometry);
  Lane lane;
  LaneRunner runner(lane_stages, &lane, {seq.geometry.rows, seq.geometry.cols});
  ASSERT_TRUE(runner.forks());
  auto serial = std::make_unique<Frame>();
  auto forked = std::make_unique<Frame>();
  for (auto* f : {serial.get(), forked.get()}) f->allocate(seq.config, seq.geometry.rows, seq.geometry.cols, 1);
  long drivable = 0;
  for (std::size_t k = 0; k < seq.scans.size(); ++k) {
    seq.load(k, *serial);
    seq.load(k, *forked);
    run_stages(serial_stages, *serial);
    runner.run(*forked, {});
    const auto want = test::perception_hashes(*serial);
    const auto got = test::perception_hashes(*forked);
    for (const auto& [name, hash] : want) EXPECT_EQ(got.at(name), hash) << name << " differs after scan " << k;
    for (uint8_t c : forked->perception.drivable) drivable += c != 0;
  }
  EXPECT_GT(drivable, 1000);  // a real result was compared
}

TEST(LaneRunnerSim, UrbanCurbsHdl64MatchesTheSerialChain) {
  expect_lanes_match_serial(test::render_scan_sequence("urban-curbs", "hdl64e-s2", 2));
}

TEST(LaneRunnerSim, HillUpVlp16WithEstimatedMountMatchesTheSerialChain) {
  expect_lanes_match_serial(test::render_scan_sequence("hill-up", "vlp16", 3, true));
}

}  // namespace
}  // namespace drivable::pipeline::runtime
