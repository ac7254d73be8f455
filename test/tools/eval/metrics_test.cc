// Evaluation metrics on tiny hand-made inputs whose answers are worked out by hand in the comments.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "tools/simcore/kitti.h"
#include "tools/simcore/metrics.h"

namespace drivable::sim {
namespace {

using pipeline::CellClass;

TEST(Counts, PrecisionRecallF1AccuracyIou) {
  Counts c;
  // truth G G G N N, predicted G G N G N: tp 2, fn 1, fp 1, tn 1.
  const bool truth[5] = {true, true, true, false, false};
  const bool pred[5] = {true, true, false, true, false};
  for (int i = 0; i < 5; ++i) c.add(truth[i], pred[i]);
  EXPECT_DOUBLE_EQ(*c.precision(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*c.recall(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*c.f1(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(*c.accuracy(), 3.0 / 5.0);
  EXPECT_DOUBLE_EQ(*c.iou(), 2.0 / 4.0);
}

TEST(Counts, EmptyDenominatorsAreNullNotZero) {
  Counts c;
  EXPECT_FALSE(c.precision().has_value());
  EXPECT_FALSE(c.accuracy().has_value());
  c.add(false, false);  // one true negative: accuracy 1, the rest undefined
  EXPECT_DOUBLE_EQ(*c.accuracy(), 1.0);
  EXPECT_FALSE(c.recall().has_value());
  EXPECT_FALSE(c.iou().has_value());
}

TEST(GroundTruthMapping, SemanticKittiClasses) {
  for (uint32_t id : {40u, 44u, 48u, 49u, 60u, 72u}) EXPECT_EQ(ground_truth_of_kitti(id, false), GroundTruth::kGround) << id;
  EXPECT_EQ(ground_truth_of_kitti(0, false), GroundTruth::kIgnore);
  EXPECT_EQ(ground_truth_of_kitti(1, true), GroundTruth::kIgnore);
  EXPECT_EQ(ground_truth_of_kitti(70, false), GroundTruth::kIgnore);
  EXPECT_EQ(ground_truth_of_kitti(70, true), GroundTruth::kNonGround);
  EXPECT_EQ(ground_truth_of_kitti(10, false), GroundTruth::kNonGround);   // car
  EXPECT_EQ(ground_truth_of_kitti(252, false), GroundTruth::kNonGround);  // moving car
  // The instance id lives in the high 16 bits and must not change the class.
  EXPECT_EQ(ground_truth_of_kitti((7u << 16) | 40u, false), GroundTruth::kGround);
  EXPECT_EQ(ground_truth_of(PointLabel::kVegetation, false), GroundTruth::kIgnore);
  EXPECT_EQ(ground_truth_of(PointLabel::kNegativeObstacle, false), GroundTruth::kNonGround);
  EXPECT_EQ(ground_truth_of(PointLabel::kGroundOther, false), GroundTruth::kGround);
}

TEST(GridCounts, UnknownTruthIsLeftOut) {
  GridCounts g;
  // truth:     D D O N U U
  // predicted: D N O D D U
  const CellClass t[6] = {CellClass::kDrivable, CellClass::kDrivable, CellClass::kObstacle,
                          CellClass::kGroundNotDrivable, CellClass::kUnknown, CellClass::kUnknown};
  const CellClass p[6] = {CellClass::kDrivable, CellClass::kGroundNotDrivable, CellClass::kObstacle,
                          CellClass::kDrivable, CellClass::kDrivable, CellClass::kUnknown};
  for (int i = 0; i < 6; ++i) g.add(t[i], p[i]);
  EXPECT_EQ(g.scored_cells, 4u);
  EXPECT_EQ(g.predicted_in_unknown, 1u);
  // drivable: tp 1 (cell 0), fn 1 (cell 1), fp 1 (cell 3) -> precision 1/2, recall 1/2, IoU 1/3.
  EXPECT_DOUBLE_EQ(*g.drivable.precision(), 0.5);
  EXPECT_DOUBLE_EQ(*g.drivable.recall(), 0.5);
  EXPECT_DOUBLE_EQ(*g.drivable.iou(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(*g.obstacle.iou(), 1.0);
  EXPECT_DOUBLE_EQ(*g.not_drivable.iou(), 0.0);  // tp 0, fp 1 (cell 1), fn 1 (cell 3)
}

TEST(Percentile, NearestRank) {
  EXPECT_FALSE(percentile({}, 50).has_value());
  EXPECT_DOUBLE_EQ(*percentile({5, 1, 3}, 50), 3);
  std::vector<double> v;
  for (int i = 100; i >= 1; --i) v.push_back(i);
  EXPECT_DOUBLE_EQ(*percentile(v, 99), 99);
  EXPECT_DOUBLE_EQ(*percentile(v, 100), 100);
  EXPECT_DOUBLE_EQ(*percentile(v, 0), 1);
}

TEST(Report, JsonHasTheIssueFieldsAndNulls) {
  EvalReport r;
  r.input = "dir \"x\"";
  r.frames = 2;
  const std::string empty = to_json(r);
  EXPECT_NE(empty.find(R"("frames": 2)"), std::string::npos);
  EXPECT_NE(empty.find(R"("ground": {"precision": null, "recall": null, "f1": null, "accuracy": null})"), std::string::npos);
  EXPECT_NE(empty.find(R"("drivable": {"precision": null, "recall": null, "iou": null})"), std::string::npos);
  EXPECT_NE(empty.find(R"("ms_per_frame": {"p50": null, "p99": null})"), std::string::npos);
  EXPECT_NE(empty.find(R"("input": "dir \"x\"")"), std::string::npos);
  r.ground_scored = true;
  r.ground.add(true, true);
  r.ground.add(false, true);
  r.ms_per_frame = {2.0, 4.0};
  const std::string full = to_json(r);
  EXPECT_NE(full.find(R"("precision": 0.500000)"), std::string::npos);
  EXPECT_NE(full.find(R"("p99": 4.000000)"), std::string::npos);
}

TEST(Report, CpuTimePerFrameSitsBesideTheWallTime) {
  EvalReport r;
  EXPECT_NE(to_json(r).find(R"("cpu_ms_per_frame": {"p50": null, "p99": null})"), std::string::npos);
  EXPECT_NE(to_text(r).find("time    n/a\n"), std::string::npos);
  // Nearest rank over 4 frames: p50 = the 2nd smallest, p99 = the largest.
  r.ms_per_frame = {9.0, 30.0, 10.0, 11.0};
  r.cpu_ms_per_frame = {6.0, 7.5, 6.5, 7.0};
  const std::string j = to_json(r);
  EXPECT_NE(j.find(R"("ms_per_frame": {"p50": 10.000000, "p99": 30.000000})"), std::string::npos) << j;
  EXPECT_NE(j.find(R"("cpu_ms_per_frame": {"p50": 6.500000, "p99": 7.500000})"), std::string::npos) << j;
  const std::string t = to_text(r);
  EXPECT_NE(t.find("time    10.00 ms per frame p50, 30.00 ms p99 (wall); CPU 6.50 ms p50, 7.50 ms p99\n"),
            std::string::npos)
      << t;
}

TEST(KittiProjection, RowsColumnsAndCollisions) {
  drivers::ImageGeometry geo;
  geo.rows = 3;
  geo.cols = 360;
  geo.row_elevation_deg[0] = -10;
  geo.row_elevation_deg[1] = 0;
  geo.row_elevation_deg[2] = 10;
  for (int r = 0; r < 3; ++r) geo.row_to_laser[static_cast<std::size_t>(r)] = 2 - r;
  drivers::RangeImage im;
  im.allocate(3, 360, 1);
  const double t10 = std::tan(10 * std::numbers::pi / 180);
  std::vector<KittiPoint> pts = {
      {10, 0, 0, 0.5f},                                // ahead, horizontal: row 1, col 0
      {-0.01f, -10, static_cast<float>(10 * t10), 1.0f},  // right (clockwise 90.06 deg), +10 deg: row 2, col 90
      {0.01f, 5, static_cast<float>(-5 * t10 * 0.8), 0},  // left (270.1 deg), -8 deg: nearest row 0
      {20, 0, 0.5f, 0},                                // same pixel as the first, farther: dropped
      {0, 0, 40, 0},                                   // straight up: outside the fan
  };
  std::vector<int32_t> source;
  const ProjectionStats st = project_points(pts, geo, im, source);
  EXPECT_EQ(st.projected, 3u);
  EXPECT_EQ(st.collisions, 1u);
  EXPECT_EQ(st.outside_fov, 1u);
  EXPECT_EQ(source[static_cast<std::size_t>(im.index(0, 1, 0))], 0);
  EXPECT_EQ(source[static_cast<std::size_t>(im.index(0, 2, 90))], 1);
  EXPECT_EQ(source[static_cast<std::size_t>(im.index(0, 0, 270))], 2);
  EXPECT_FLOAT_EQ(im.range_m[static_cast<std::size_t>(im.index(0, 1, 0))], 10.0f);
  EXPECT_EQ(im.intensity[static_cast<std::size_t>(im.index(0, 1, 0))], 128);
  EXPECT_EQ(im.row_laser[2], 0);
}

}  // namespace
}  // namespace drivable::sim
