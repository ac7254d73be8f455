// The daemon reports what the ground shows about the sensor's mount: the estimate when no pose is configured, and a
// warning when a configured pose disagrees with the ground (a knocked or mis-configured sensor). Replays a capture
// of our simulator (open ground, sensor 1.8 m up, level).
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "test/support/process.h"
#include "test/support/temp_dir.h"
#include "test/support/test_paths.h"

namespace drivable::test {
namespace {

using namespace std::chrono_literals;

std::string binary(const char* folder, const char* name) { return (binary_dir() / folder / name).string(); }

class DrivabledMountReport : public ::testing::Test {
 protected:
  void SetUp() override {
    const ProcessResult sim = run_process({binary("tools", "drivable-sim"), "--scene",
                                           (source_dir() / "test" / "scenes" / "open-area.yaml").string(), "--sensor",
                                           "vlp16", "--frames", "13", "--out", dir_.path().string(), "--no-grid"},
                                          120s);  // the capture only: the truth grids took two thirds of the time
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
  }
  ProcessResult replay(const std::vector<std::string>& extra) {
    std::vector<std::string> argv{binary("daemon", "drivabled"), "--replay", (dir_.path() / "capture.pcap").string(),
                                  "--sensor", "vlp16", "--speed", "max"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return run_process(argv, 120s);
  }
  TempDir dir_{"drivabled-mount"};
};

TEST_F(DrivabledMountReport, WithoutAPoseTheStatusGivesTheEstimatedMount) {
  const ProcessResult r = replay({});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string all = r.out + r.err;
  EXPECT_NE(all.find("mount estimated from the ground: height 1.8"), std::string::npos) << all;
  EXPECT_EQ(all.find("DISAGREES"), std::string::npos);
}

TEST_F(DrivabledMountReport, AConfiguredPoseThatDisagreesWithTheGroundIsReported) {
  // Configured 1.0 m up, really 1.8 m: the ground shows at z = -0.8 in the vehicle frame.
  const ProcessResult wrong = replay({"--mount", "0,0,1.0,0,0,0"});
  ASSERT_EQ(wrong.exit_code, 0) << wrong.err;
  const std::string all = wrong.out + wrong.err;
  EXPECT_NE(all.find("the configured mounting pose disagrees with the ground"), std::string::npos) << all;
  EXPECT_NE(all.find("the ground shows height 1.8"), std::string::npos) << all;
  // The right pose raises nothing.
  const ProcessResult right = replay({"--mount", "0,0,1.8,0,0,0"});
  ASSERT_EQ(right.exit_code, 0) << right.err;
  EXPECT_EQ((right.out + right.err).find("disagrees"), std::string::npos) << right.out + right.err;
}

}  // namespace
}  // namespace drivable::test
