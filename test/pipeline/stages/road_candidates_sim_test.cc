// road_candidates on simulated rotations of real scenes (rendered in-process as drivable-sim renders them): on the
// labels and points the chain hands the road stage, every candidate pixel must be the per-pixel reference's
// (road_candidates_reference.h). The synthetic images of road_candidates_test.cc exercise the corner cases; these
// frames have the mix of long ground runs, holes, kerbs and strides of real sensors. Each scan's fingerprints
// (FNV-1a of the candidate image and of the road stage's outputs) are printed, so that two builds can be compared.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/stages/perception.h"
#include "pipeline/stages/road_candidates.h"
#include "pipeline/stages/road_labelling.h"
#include "test/pipeline/runtime/perception_hash.h"
#include "test/pipeline/stages/road_candidates_reference.h"
#include "test/pipeline/stages/sim_scan_sequence.h"

namespace drivable::pipeline {
namespace {

// As RoadStage: the farthest grid corner from the vehicle, metres.
float grid_reach(const GridShape& g) {
  const float fx = std::max(static_cast<float>(g.vehicle_row), static_cast<float>(g.rows - g.vehicle_row)) * g.cell_m;
  const float fy = std::max(static_cast<float>(g.vehicle_col), static_cast<float>(g.cols - g.vehicle_col)) * g.cell_m;
  return std::sqrt(fx * fx + fy * fy);
}

void expect_candidates_match_reference(const std::string& scene, const std::string& model, int frames) {
  const test::SimScanSequence seq = test::render_scan_sequence(scene, model, frames);
  ASSERT_GE(seq.scans.size(), 1u);
  const int rows = seq.geometry.rows, cols = seq.geometry.cols;
  const auto pixels = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  const config::PerceptionConfig& pc = seq.config.perception;
  SmoothnessParams params;
  params.angle_threshold_rad = static_cast<float>(pc.angle_smoothness);
  params.neighbours = std::clamp(pc.smoothness_neighbours, 1, kMaxSmoothnessNeighbours);
  const float reach = grid_reach(GridShape::from(seq.config.grid));
  std::vector<float> elevation(seq.geometry.row_elevation_deg.begin(),
                               seq.geometry.row_elevation_deg.begin() + rows);
  std::vector<float> s_dth(static_cast<std::size_t>(rows));
  std::vector<int32_t> stride(static_cast<std::size_t>(rows));
  std::vector<int32_t> index(3 * static_cast<std::size_t>(cols));
  std::vector<float> gaps(2 * static_cast<std::size_t>(cols));
  std::vector<uint8_t> labels(pixels), candidate(pixels);

  StageList stages = make_perception_stages(seq.config, seq.geometry);
  auto frame = std::make_unique<Frame>();
  frame->allocate(seq.config, rows, cols, 1);
  long compared = 0, found = 0;
  for (std::size_t k = 0; k < seq.scans.size(); ++k) {
    seq.load(k, *frame);
    auto& b = frame->perception;
    for (auto& stage : stages) {
      if (stage->name() == "road") {
        // The road stage's inputs, formed as RoadStage::process forms them.
        const auto height = static_cast<float>(b.sensor_height_m), tilt = static_cast<float>(b.sensor_tilt_deg);
        distance_thresholds(elevation, cols, height, tilt, static_cast<float>(pc.distance_smoothness_factor), reach,
                            s_dth);
        neighbour_strides(elevation, cols, height, 0.0f, params.min_neighbour_spacing_m, reach, stride);
        for (std::size_t r = 0; r < s_dth.size(); ++r) s_dth[r] *= static_cast<float>(stride[r]);
        road_input_labels(std::span<const int32_t>(b.pixel_cell).first(pixels),
                          std::span<const uint8_t>(b.point_label).first(pixels), b.step_cell, labels);
        const PointsView points = range_map_points(*frame);
        const int count = road_candidates(points, labels, rows, cols, s_dth, stride, params, index, gaps, candidate);
        const std::vector<uint8_t> want =
            test::reference_road_candidates(points, labels, rows, cols, s_dth, stride, params);
        long mismatches = 0, expected = 0;
        for (std::size_t i = 0; i < pixels; ++i) {
          mismatches += candidate[i] != want[i];
          expected += want[i];
        }
        EXPECT_EQ(mismatches, 0) << scene << " " << model << " scan " << k;
        EXPECT_EQ(count, expected) << scene << " " << model << " scan " << k;
        compared += static_cast<long>(pixels);
        found += expected;
        std::printf("HASH %s %s scan %zu candidates %d %016llx\n", scene.c_str(), model.c_str(), k, count,
                    static_cast<unsigned long long>(drivable::test::fnv1a(candidate)));
      }
      stage->process(*frame);
    }
    const auto h = drivable::test::perception_hashes(*frame);
    std::printf("HASH %s %s scan %zu road_pixel %016llx road_area %016llx drivable %016llx grid %016llx\n",
                scene.c_str(), model.c_str(), k, static_cast<unsigned long long>(h.at("road_pixel")),
                static_cast<unsigned long long>(h.at("road_area")), static_cast<unsigned long long>(h.at("drivable")),
                static_cast<unsigned long long>(h.at("grid.cls")));
  }
  EXPECT_GT(compared, 0);
  // Real candidates were compared: at least a few hundred road pixels per scan.
  EXPECT_GT(found, 200 * static_cast<long>(seq.scans.size()));
}

TEST(RoadCandidatesSim, UrbanCurbsHdl64SameAsThePerPixelContract) {
  expect_candidates_match_reference("urban-curbs", "hdl64e-s2", 1);
}

TEST(RoadCandidatesSim, ParkingLotVlp16SameAsThePerPixelContract) {
  expect_candidates_match_reference("parking-lot", "vlp16", 2);
}

TEST(RoadCandidatesSim, HillUpHeliosSameAsThePerPixelContract) {
  expect_candidates_match_reference("hill-up", "rs-helios", 1);
}

}  // namespace
}  // namespace drivable::pipeline
