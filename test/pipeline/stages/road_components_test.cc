// keep_large_components (road_labelling.h) against a breadth-first flood fill written from the header's contract,
// on random range maps: candidates in runs and holes, height steps around the link limit, columns that wrap, one-
// and two-column maps, and anchors of both strengths. The scratch arrays start with garbage, so no result may
// depend on their previous contents.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/road_labelling.h"

namespace drivable::pipeline {
namespace {

constexpr float kStep = 0.1f;  // link limit, metres

struct Map {
  int rows = 0, cols = 0;
  std::vector<float> x, y, z, r;
  std::vector<uint8_t> candidate;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, r}; }
};

// Candidates in runs (probability `fill` per run), heights mostly flat with steps near kStep, points scattered
// ahead, beside and far from the vehicle so that both anchors and neither occur.
Map random_map(int rows, int cols, float fill, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Map m;
  m.rows = rows;
  m.cols = cols;
  float level = 0.0f;
  bool on = false;
  for (int i = 0; i < rows * cols; ++i) {
    if (u(rng) < 0.25f) on = u(rng) < fill;  // a new run or hole
    if (u(rng) < 0.08f) level += (u(rng) < 0.5f ? -1.0f : 1.0f) * (u(rng) < 0.5f ? 0.09f : 0.12f);
    m.candidate.push_back(on ? 1 : 0);
    const float px = 30.0f * u(rng) - 10.0f, py = (u(rng) < 0.5f ? 0.5f : 6.0f) * (2.0f * u(rng) - 1.0f);
    m.x.push_back(px);
    m.y.push_back(py);
    m.z.push_back(level + 0.02f * u(rng));
    m.r.push_back(1.0f);
  }
  return m;
}

// The contract: 4-connected components of the candidates (columns wrap; neighbours whose z differ by more than the
// limit are apart); the strongest anchor any component of at least min_pixels has (ahead > near > none) selects
// the large components kept. With `ramp`, a link between rows needs kMaxRampLinkStepM when its lower pixel is a ramp
// pixel or its higher one a kRampBothWays pixel.
std::vector<uint8_t> flood_fill_reference(const Map& m, int min_pixels, const ComponentAnchor& a,
                                          const std::vector<uint8_t>* ramp = nullptr) {
  const int n = m.rows * m.cols;
  std::vector<int> component(static_cast<std::size_t>(n), -1);
  struct Info {
    int pixels = 0;
    bool near = false, ahead = false;
  };
  std::vector<Info> info;
  std::vector<int> queue;
  for (int seed = 0; seed < n; ++seed) {
    if (!m.candidate[static_cast<std::size_t>(seed)] || component[static_cast<std::size_t>(seed)] >= 0) continue;
    const int id = static_cast<int>(info.size());
    info.emplace_back();
    queue.assign(1, seed);
    component[static_cast<std::size_t>(seed)] = id;
    while (!queue.empty()) {
      const int i = queue.back();
      queue.pop_back();
      const auto ui = static_cast<std::size_t>(i);
      Info& c = info.back();
      ++c.pixels;
      const float d2 = m.x[ui] * m.x[ui] + m.y[ui] * m.y[ui];
      if (d2 <= a.radius_m * a.radius_m) {
        c.near = c.near || std::fabs(m.z[ui]) <= a.band_m;
        c.ahead = c.ahead || (std::fabs(m.y[ui]) <= a.corridor_half_width_m &&
                              std::fabs(m.z[ui]) <= a.band_m + a.corridor_grade * std::fabs(m.x[ui]));
      }
      const int row = i / m.cols, col = i % m.cols;
      const int neighbours[4] = {row * m.cols + (col + 1) % m.cols, row * m.cols + (col + m.cols - 1) % m.cols,
                                 row + 1 < m.rows ? i + m.cols : -1, row > 0 ? i - m.cols : -1};
      for (int j : neighbours) {
        if (j < 0) continue;
        const auto uj = static_cast<std::size_t>(j);
        const bool across_rows = j / m.cols != row;
        const std::size_t lower = m.z[ui] <= m.z[uj] ? ui : uj, higher = lower == ui ? uj : ui;
        const bool on_ramp = ramp != nullptr && across_rows &&
                             ((*ramp)[lower] != 0 || (*ramp)[higher] == kRampBothWays);
        const float limit = on_ramp ? kMaxRampLinkStepM : kStep;
        if (!m.candidate[uj] || component[uj] >= 0 || std::fabs(m.z[ui] - m.z[uj]) > limit) continue;
        component[uj] = id;
        queue.push_back(j);
      }
    }
  }
  int strength = 0;  // 2 ahead, 1 near
  for (const Info& c : info) {
    if (c.pixels >= min_pixels) strength = std::max(strength, c.ahead ? 2 : (c.near ? 1 : 0));
  }
  std::vector<uint8_t> road(static_cast<std::size_t>(n), 0);
  for (int i = 0; i < n; ++i) {
    const int id = component[static_cast<std::size_t>(i)];
    if (id < 0) continue;
    const Info& c = info[static_cast<std::size_t>(id)];
    const bool strong_enough = strength == 2 ? c.ahead : (strength == 1 ? c.near : true);
    road[static_cast<std::size_t>(i)] = c.pixels >= min_pixels && strong_enough ? 1 : 0;
  }
  return road;
}

TEST(RoadComponents, SameRoadAsAFloodFillOnRandomMaps) {
  std::mt19937 rng(5);
  // Widths below, at and across the 64-pixel blocks of keep_large_components, with a partial last block.
  const int shapes[][2] = {{1, 1}, {1, 2}, {3, 1}, {2, 2}, {4, 7}, {6, 30}, {16, 64}, {9, 33}, {3, 150}, {4, 128}};
  int kept_maps = 0, partial_maps = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = shapes[trial % 10][0], cols = shapes[trial % 10][1];
    const Map m = random_map(rows, cols, trial % 3 == 0 ? 0.9f : 0.6f, rng);
    ComponentAnchor anchor;
    anchor.radius_m = trial % 4 == 0 ? 3.0f : 10.0f;
    const int min_pixels = trial % 5 == 0 ? 1 : 1 + (rows * cols) / 20;
    const auto n = static_cast<std::size_t>(rows * cols);
    std::vector<int32_t> parent(n, -7), size(n, 1 << 29);
    std::vector<uint8_t> road(n, 9);
    const int kept = keep_large_components(m.candidate, m.view(), kStep, rows, cols, min_pixels, anchor, parent,
                                           size, road);
    const std::vector<uint8_t> expected = flood_fill_reference(m, min_pixels, anchor);
    ASSERT_EQ(road, expected) << "trial " << trial << " (" << rows << " x " << cols << ")";
    const int expected_kept = static_cast<int>(std::count(expected.begin(), expected.end(), uint8_t{1}));
    EXPECT_EQ(kept, expected_kept) << "trial " << trial;
    const int candidates = static_cast<int>(std::count(m.candidate.begin(), m.candidate.end(), uint8_t{1}));
    kept_maps += expected_kept > 0 ? 1 : 0;
    partial_maps += expected_kept > 0 && expected_kept < candidates ? 1 : 0;
  }
  // The maps exercise both outcomes: some road, and road that is only part of the candidates.
  EXPECT_GT(kept_maps, 100);
  EXPECT_GT(partial_maps, 50);
}

TEST(RoadComponents, RampPixelsTightenOnlyTheLinksAcrossRowsOnRandomMaps) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const int shapes[][2] = {{2, 2}, {4, 7}, {6, 30}, {16, 64}, {9, 33}, {3, 150}, {4, 128}};
  int differ = 0;
  for (int trial = 0; trial < 140; ++trial) {
    const int rows = shapes[trial % 7][0], cols = shapes[trial % 7][1];
    Map m = random_map(rows, cols, 0.8f, rng);
    // Heights between the two limits, so that the ramp decides: rows alternate between two levels 0.06 apart.
    for (std::size_t i = 0; i < m.z.size(); ++i) m.z[i] = ((i / static_cast<std::size_t>(cols)) % 2) * 0.06f + 0.01f * u(rng);
    std::vector<uint8_t> ramp(m.z.size());
    for (auto& v : ramp) {
      const float p = u(rng);
      v = p < 0.15f ? kRampBelowOnly : (p < 0.3f ? kRampBothWays : 0);
    }
    const auto n = static_cast<std::size_t>(rows * cols);
    std::vector<int32_t> parent(n, -7), size(n, 1 << 29);
    std::vector<uint8_t> road(n, 9);
    const int min_pixels = 1 + (rows * cols) / 10;
    keep_large_components(m.candidate, m.view(), kStep, rows, cols, min_pixels, ComponentAnchor{}, parent, size, road,
                          ramp);
    ASSERT_EQ(road, flood_fill_reference(m, min_pixels, ComponentAnchor{}, &ramp)) << "trial " << trial;
    differ += road != flood_fill_reference(m, min_pixels, ComponentAnchor{}) ? 1 : 0;
  }
  EXPECT_GT(differ, 20);  // the ramps changed the road of many maps
}

TEST(RoadComponents, ALinkAcrossTheWrapJoinsRunsAtBothEnds) {
  // One row of 12: candidates in columns 0-2 and 9-11 at the same height, linked only across the wrap; with
  // min_pixels 6 they are road only as one component.
  Map m;
  m.rows = 1;
  m.cols = 12;
  for (int c = 0; c < 12; ++c) {
    m.candidate.push_back(c <= 2 || c >= 9 ? 1 : 0);
    m.x.push_back(2.0f);
    m.y.push_back(0.0f);
    m.z.push_back(0.0f);
    m.r.push_back(1.0f);
  }
  std::vector<int32_t> parent(12), size(12);
  std::vector<uint8_t> road(12);
  EXPECT_EQ(keep_large_components(m.candidate, m.view(), kStep, 1, 12, 6, ComponentAnchor{}, parent, size, road), 6);
  m.z[11] = 0.5f;  // a step at the wrap: two components of 3 and 2 + 1
  EXPECT_EQ(keep_large_components(m.candidate, m.view(), kStep, 1, 12, 6, ComponentAnchor{}, parent, size, road), 0);
}

}  // namespace
}  // namespace drivable::pipeline
