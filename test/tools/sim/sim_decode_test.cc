// End to end through the normal drivers: a rendered capture decodes with the model's decoder and the scan
// assembler into the expected number of rotations, and the decoded pixels find their truth points (same laser,
// azimuth and range), for every model the issue names.
#include <gtest/gtest.h>

#include <filesystem>

#include "config/config.h"
#include "drivers/registry/registry.h"
#include "tools/simcore/capture.h"
#include "tools/simcore/match.h"
#include "tools/simcore/replay.h"
#include "tools/simcore/scene_yaml.h"
#include "test/support/temp_dir.h"

namespace drivable::sim {
namespace {

constexpr const char* kScene = R"(name: decode
road: [{from: [-60, 0], to: [110, 0], width_m: 7}]
sidewalks: [{from: [-60, 4.5], to: [110, 4.5], width_m: 2, height_m: 0.15}]
obstacles:
  - {type: car, x: 12, y: -2}
  - {type: wall, from: [-60, 6], to: [110, 6], height_m: 3}
trajectory: {speed_mps: 5}
)";

class SimDecode : public ::testing::TestWithParam<const char*> {};

TEST_P(SimDecode, CaptureDecodesAndMatchesTruth) {
  const drivers::SensorModel* model = drivers::find_model(GetParam());
  ASSERT_NE(model, nullptr) << GetParam();
  const SceneResult parsed = parse_scene(kScene, "decode");
  ASSERT_TRUE(parsed.ok());
  const World world(parsed.scene);
  const drivable::test::TempDir temp(std::string("drivable-sim-decode-") + GetParam());
  const auto& dir = temp.path();
  CaptureOptions o;
  o.frames = 2;
  o.out_dir = dir.string();
  o.truth_grid = false;
  o.sweep.mount.z = 1.8;
  auto encoder = drivers::make_encoder(*model, model->nominal, false);
  ASSERT_NE(encoder, nullptr);
  const CaptureSummary sum = write_capture(world, *model, model->nominal, *encoder, o);
  EXPECT_EQ(sum.frames, 2);
  EXPECT_GT(sum.data_packets, 0u);

  std::vector<PoseRow> poses;
  std::string err;
  ASSERT_TRUE(read_poses_csv((dir / "poses.csv").string(), poses, err)) << err;
  ASSERT_EQ(poses.size(), 2u);
  std::vector<int64_t> starts;
  for (const auto& p : poses) starts.push_back(p.time_ns);

  const drivers::ImageGeometry geo = drivers::make_geometry(model->nominal, model->columns_at(600.0), 1);
  config::Config cfg;
  std::vector<pipeline::Frame> frames(4);
  for (auto& f : frames) f.scan.image.allocate(geo.rows, geo.cols, 1);
  int scored_frames = 0;
  uint64_t matched = 0, unmatched = 0;
  double range_error = 0;
  std::vector<TruthPoint> truth;
  std::vector<uint8_t> labels;
  TruthIndex index;
  const ReplayStats st = replay_capture((dir / "capture.pcap").string(), *model, model->nominal, geo, ReplayOptions{},
                                        frames, [&](pipeline::Frame& f) {
                                          const int k = frame_of_scan(f.scan, starts);
                                          if (k < 0 || !f.scan.complete) return;
                                          ASSERT_TRUE(read_points(scan_file(dir.string(), "points", k), truth, err));
                                          index.build(truth);
                                          const MatchStats m = label_pixels(f.scan.image, index, truth,
                                                                            model->distance_unit_m, labels);
                                          matched += m.matched;
                                          unmatched += m.unmatched;
                                          range_error += m.sum_abs_range_error_m;
                                          ++scored_frames;
                                        });
  ASSERT_TRUE(st.error.empty()) << st.error;
  EXPECT_EQ(st.rejected_packets, 0u);
  EXPECT_GE(st.scans, 2u);
  EXPECT_EQ(scored_frames, 2) << "every simulated rotation decodes as one complete scan";
  ASSERT_GT(matched, 1000u);
  EXPECT_LT(static_cast<double>(unmatched) / static_cast<double>(matched + unmatched), 0.01);
  EXPECT_LT(range_error / static_cast<double>(matched), 2.0 * model->distance_unit_m);
}

INSTANTIATE_TEST_SUITE_P(Models, SimDecode, ::testing::Values("vlp16", "hdl64e-s2", "rs-helios", "c32-v4"),
                         [](const auto& param_info) {
                           std::string s = param_info.param;
                           for (char& c : s) c = (c == '-') ? '_' : c;
                           return s;
                         });

}  // namespace
}  // namespace drivable::sim
