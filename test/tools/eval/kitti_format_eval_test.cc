// SemanticKITTI-format frames from the simulator (drivable-sim --kitti-out, tools/simcore/kitti_writer.h) and
// drivable-eval's KITTI path on them (tools/simcore/evaluate.h eval_kitti, the tool's code): the files hold the
// rendered returns in the sensor frame with the right classes and poses, and the KITTI path scores ground like
// the capture path on the same rendering. Thresholds: measured 2026-12-13 (urban-curbs, HDL-64E S2, 2 rotations,
// default configuration) minus about 0.5 points; raise them as the method improves.
// Also runs any SemanticKITTI frame found under shared/data/kitti/ (none on this machine: skipped loudly).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/registry/registry.h"
#include "test/support/process.h"
#include "test/support/test_paths.h"
#include "tools/sim/scene_capture.h"
#include "tools/simcore/capture.h"
#include "tools/simcore/evaluate.h"
#include "tools/simcore/kitti_writer.h"
#include "tools/simcore/scene_yaml.h"

namespace drivable::sim {
namespace {

namespace fs = std::filesystem;

constexpr int kFrames = 2;
constexpr double kGroundF1WithMount = 0.947;       // measured 0.9526
constexpr double kGroundF1EstimatedMount = 0.945;  // measured 0.9500
constexpr double kMaxF1GapToCapturePath = 0.01;    // measured 0.0003: both paths see the same returns

class KittiFormat : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const fs::path scene_path = drivable::test::source_dir() / "test" / "scenes" / "urban-curbs.yaml";
    const SceneResult parsed = load_scene_file(scene_path.string());
    ASSERT_TRUE(parsed.ok()) << parsed.errors[0].to_string();
    scene_ = new Scene(parsed.scene);
    model_ = drivers::find_model("hdl64e-s2");
    ASSERT_NE(model_, nullptr);
    // One folder per process: ctest runs each test of this file as its own process, possibly in parallel.
    root_ = new fs::path(fs::temp_directory_path() / ("drivable_kitti_format_test_" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    const World world(*scene_);
    options_ = new CaptureOptions(scene_capture_options(*scene_, kFrames, (*root_ / "sim").string(), scene_path.string()));
    options_->truth_grid = false;  // ground scores only: the KITTI path has no grid truth
    auto encoder = drivers::make_encoder(*model_, model_->nominal, false);
    ASSERT_TRUE(encoder);
    write_capture(world, *model_, model_->nominal, *encoder, *options_);
    summary_ = write_kitti_frames(world, *model_, model_->nominal, options_->sweep, options_->out_dir, kitti_dir());
    ready_ = true;
  }
  static void TearDownTestSuite() {
    if (root_ != nullptr) fs::remove_all(*root_);
    delete root_;
    delete options_;
    delete scene_;
  }
  void SetUp() override { ASSERT_TRUE(ready_) << "rendering the frames failed (see the suite set-up above)"; }

  static std::string kitti_dir() { return (*root_ / "kitti").string(); }
  static std::string frame_file(const char* sub, int f, const char* ext) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.%s", f, ext);
    return kitti_dir() + "/" + sub + "/" + name;
  }
  static EvalOptions kitti_options(bool with_mount) {
    EvalOptions o;
    for (int f = 0; f < kFrames; ++f) {
      o.kitti_bins.push_back(frame_file("velodyne", f, "bin"));
      o.kitti_labels.push_back(frame_file("labels", f, "label"));
    }
    o.sensor = std::string(model_->id);
    if (with_mount) o.mount_text = kitti_mount_text(options_->sweep.mount);
    o.poses_path = kitti_dir() + "/poses.txt";
    o.kitti_calib = kitti_dir() + "/calib.txt";
    return o;
  }

  static inline Scene* scene_ = nullptr;
  static inline const drivers::SensorModel* model_ = nullptr;
  static inline fs::path* root_ = nullptr;
  static inline CaptureOptions* options_ = nullptr;
  static inline KittiExportSummary summary_;
  static inline bool ready_ = false;
};

TEST_F(KittiFormat, FilesHoldEveryRenderedReturnInTheSensorFrame) {
  ASSERT_EQ(summary_.frames, kFrames);
  uint64_t total = 0;
  std::map<uint16_t, uint64_t> classes;
  for (int f = 0; f < kFrames; ++f) {
    std::vector<TruthPoint> truth;
    std::vector<KittiPoint> pts;
    std::vector<uint32_t> labels;
    std::string err;
    ASSERT_TRUE(read_points(scan_file(options_->out_dir, "points", f), truth, err)) << err;
    ASSERT_TRUE(read_kitti_bin(frame_file("velodyne", f, "bin"), pts, err)) << err;
    ASSERT_TRUE(read_kitti_label(frame_file("labels", f, "label"), labels, err)) << err;
    ASSERT_EQ(pts.size(), truth.size());
    ASSERT_EQ(labels.size(), truth.size());
    total += pts.size();
    // Same multiset of ranges as the truth (the writer reorders only within a firing group).
    double truth_sum = 0.0, kitti_sum = 0.0;
    for (const auto& t : truth) truth_sum += t.range_m;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const KittiPoint& p = pts[i];
      kitti_sum += std::sqrt(double{p.x} * p.x + double{p.y} * p.y + double{p.z} * p.z);
      const uint16_t id = static_cast<uint16_t>(labels[i] & 0xFFFFu);
      ++classes[id];
      if (id == kitti_class::kRoad) {
        // Sensor frame, 1.8 m above a flat road with 2 % crossfall: the road is 1.8 m below, not at z = 0 (world).
        EXPECT_NEAR(p.z, -1.8, 0.15) << "frame " << f << " point " << i;
      }
    }
    EXPECT_NEAR(kitti_sum, truth_sum, 1e-6 * truth_sum) << "frame " << f;
    // Firing order: the clockwise azimuth grows through the rotation (sampled every 5000 points, about 14 deg
    // apart; 10 deg of slack for the lasers' azimuth offsets, which also wrap the first and last groups).
    double last = -360.0;
    for (std::size_t i = 0; i < pts.size(); i += 5000) {
      double az = std::atan2(-pts[i].y, pts[i].x) * 180.0 / std::numbers::pi;
      if (az < 0) az += 360.0;
      if (i < pts.size() / 2 && az > 270.0) az -= 360.0;
      if (i >= pts.size() / 2 && az < 90.0) az += 360.0;
      EXPECT_GT(az, last - 10.0) << "frame " << f << " point " << i;
      last = az;
    }
    EXPECT_GT(last, 300.0) << "the samples cover the rotation";
  }
  EXPECT_EQ(total, summary_.points);
  // urban-curbs has a road, raised sidewalks, walls, poles, a car and a pedestrian: each class must appear.
  for (uint16_t id : {kitti_class::kRoad, kitti_class::kSidewalk, kitti_class::kBuilding, kitti_class::kPole,
                      kitti_class::kCar, kitti_class::kPerson})
    EXPECT_GT(classes[id], 20u) << "SemanticKITTI class " << id;
  EXPECT_EQ(classes[0], 0u) << "no return is unlabelled";
}

TEST_F(KittiFormat, PosesConvertBackToTheVehiclePoses) {
  std::vector<Eigen::Isometry3d> cam;
  std::vector<PoseRow> rows;
  std::string err;
  ASSERT_TRUE(read_kitti_poses(kitti_dir() + "/poses.txt", cam, err)) << err;
  ASSERT_TRUE(read_poses_csv(options_->out_dir + "/poses.csv", rows, err)) << err;
  ASSERT_EQ(cam.size(), rows.size());
  std::ifstream calib(kitti_dir() + "/calib.txt");
  std::string line;
  Eigen::Isometry3d tr = Eigen::Isometry3d::Identity();
  bool found = false;
  while (std::getline(calib, line)) {
    if (line.rfind("Tr:", 0) != 0) continue;
    std::istringstream s(line.substr(3));
    for (int i = 0; i < 12; ++i) s >> tr.matrix()(i / 4, i % 4);
    found = static_cast<bool>(s);
  }
  ASSERT_TRUE(found);
  // KITTI camera axes: the scanner's x (forward) is the camera's z.
  EXPECT_NEAR(tr.linear()(2, 0), 1.0, 1e-12);
  for (std::size_t k = 0; k < cam.size(); ++k) {
    const Eigen::Isometry3d back = tr.inverse() * cam[k] * tr;
    EXPECT_TRUE(back.matrix().isApprox(rows[k].pose.matrix().matrix(), 1e-9)) << "pose " << k;
  }
  ASSERT_GE(cam.size(), 2u);
  EXPECT_GT(cam[1].translation().z() - cam[0].translation().z(), 0.5) << "driving forward = camera +z";
}

TEST_F(KittiFormat, EvaluatesWithTheSceneMount) {
  const EvalReport r = eval_kitti(kitti_options(true));
  if (std::getenv("DRIVABLE_ACCURACY_PRINT") != nullptr) std::fprintf(stderr, "%s", to_text(r).c_str());
  EXPECT_EQ(r.frames, kFrames);
  ASSERT_TRUE(r.ground_scored);
  EXPECT_GE(*r.ground.f1(), kGroundF1WithMount);
  EXPECT_FALSE(r.grid_scored);
  EXPECT_GT(r.points_matched, 0.99 * static_cast<double>(summary_.points)) << "pixel collisions lose few points";
}

TEST_F(KittiFormat, EvaluatesWithAnEstimatedMount) {
  const EvalReport r = eval_kitti(kitti_options(false));
  if (std::getenv("DRIVABLE_ACCURACY_PRINT") != nullptr) std::fprintf(stderr, "%s", to_text(r).c_str());
  EXPECT_EQ(r.frames, kFrames);
  ASSERT_TRUE(r.ground_scored);
  EXPECT_GE(*r.ground.f1(), kGroundF1EstimatedMount);
}

TEST_F(KittiFormat, GroundScoreMatchesTheCapturePath) {
  const EvalReport k = eval_kitti(kitti_options(true));
  EvalOptions so;
  so.sim_dir = options_->out_dir;
  const EvalReport s = eval_sim(so);
  ASSERT_TRUE(k.ground_scored);
  ASSERT_TRUE(s.ground_scored);
  EXPECT_EQ(s.frames, kFrames);
  EXPECT_NEAR(*k.ground.f1(), *s.ground.f1(), kMaxF1GapToCapturePath);
  // The same returns are scored: the point counts agree to a percent (collisions, unmatched decoded points).
  EXPECT_NEAR(static_cast<double>(k.ground.total()), static_cast<double>(s.ground.total()),
              0.01 * static_cast<double>(s.ground.total()));
}

// Issue 6's command lines, end to end through the two executables.
TEST(KittiCommandLine, SimWritesFramesThatDrivableEvalScores) {
  using namespace std::chrono_literals;
  const fs::path tools = drivable::test::binary_dir() / "tools";
  const fs::path dir = fs::temp_directory_path() / ("drivable_kitti_cli_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string kitti = (dir / "kitti").string();
  const auto sim = drivable::test::run_process(
      {(tools / "drivable-sim").string(), "--scene",
       (drivable::test::source_dir() / "test" / "scenes" / "road-blocked.yaml").string(), "--sensor", "hdl64e-s2",
       "--frames", "2", "--no-grid", "--out", (dir / "sim").string(), "--kitti-out", kitti},
      120s);
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  EXPECT_NE(sim.out.find("2 SemanticKITTI frames"), std::string::npos) << sim.out;
  const std::string json = (dir / "eval.json").string();
  const auto eval = drivable::test::run_process(
      {(tools / "drivable-eval").string(), "--kitti-bin", kitti + "/velodyne/000000.bin", kitti + "/velodyne/000001.bin",
       "--kitti-label", kitti + "/labels/000000.label", kitti + "/labels/000001.label", "--sensor", "hdl64e-s2",
       "--poses", kitti + "/poses.txt", "--kitti-calib", kitti + "/calib.txt", "--json", json},
      120s);
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const std::string report = drivable::test::read_file(json);
  EXPECT_NE(report.find("\"frames\": 2"), std::string::npos) << report;
  EXPECT_EQ(report.find("\"f1\": null"), std::string::npos) << "ground is scored: " << report;
  EXPECT_NE(drivable::test::read_file(kitti + "/README").find("--mount 0,0,1.8,0,0,0"), std::string::npos);
  fs::remove_all(dir);
}

// Real SemanticKITTI frames, when someone places them in shared/data/kitti/ (velodyne/*.bin + labels/*.label of
// one sequence). None exist on this machine.
TEST(KittiRealFrames, GroundScoreOnSemanticKittiIfPresent) {
  const auto shared = drivable::test::shared_dir();
  const fs::path dir = shared ? *shared / "data" / "kitti" : fs::path();
  if (!shared || !fs::exists(dir / "velodyne") || !fs::exists(dir / "labels")) {
    std::fprintf(stderr, "\n*** SKIPPED: no SemanticKITTI frames in shared/data/kitti/ (velodyne/, labels/) ***\n\n");
    GTEST_SKIP() << "no SemanticKITTI frames in shared/data/kitti/";
  }
  EvalOptions o;
  std::vector<fs::path> bins;
  for (const auto& e : fs::directory_iterator(dir / "velodyne"))
    if (e.path().extension() == ".bin") bins.push_back(e.path());
  std::sort(bins.begin(), bins.end());
  if (bins.size() > 5) bins.resize(5);
  for (const auto& b : bins) {
    o.kitti_bins.push_back(b.string());
    o.kitti_labels.push_back((dir / "labels" / b.stem()).string() + ".label");
  }
  ASSERT_FALSE(o.kitti_bins.empty());
  o.sensor = "hdl64e-s2";
  // SemanticKITTI's scanner is 1.73 m above the ground (Geiger et al. 2013).
  o.mount_text = "0,0,1.73,0,0,0";
  const EvalReport r = eval_kitti(o);
  std::fprintf(stderr, "%s", to_text(r).c_str());
  ASSERT_TRUE(r.ground_scored);
  // Not a regression threshold (no measurement exists yet): the chain must find most of the labelled ground.
  EXPECT_GT(*r.ground.f1(), 0.8);
}

}  // namespace
}  // namespace drivable::sim
