// init_reference_touched (ground_model.h) reads a cell once per run of neighbouring pixels in that cell and carries the
// sum of its low points in a register: on scans made of runs, broken by pixels outside the map and revisiting cells,
// G and the low counts equal init_reference's bit for bit, the touched list holds the cells with a low point in the
// order of their first one, and a cell with more low points than a uint16 holds keeps the saturated count.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/ground_model.h"

namespace drivable::pipeline {
namespace {

constexpr auto kGroundCell = static_cast<uint8_t>(CellState::kGround);
constexpr auto kObstacleCell = static_cast<uint8_t>(CellState::kObstacle);

struct Scan {
  std::vector<float> x, y, z, range;
  std::vector<int32_t> pixel_cell;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, range}; }
  void add(int32_t cell, float height) {
    pixel_cell.push_back(cell);
    x.push_back(0.0f);
    y.push_back(0.0f);
    z.push_back(height);
    range.push_back(5.0f);
  }
};

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(GroundReferenceRuns, RunsOfPixelsPerCellGiveTheFullPassGScanAfterScan) {
  const int cells = 30 * 40;
  const GroundModelParams params;
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::uniform_int_distribution<int> length(1, 12), any_cell(0, cells - 1);
  std::vector<uint16_t> low_count(cells, 0), full_count(cells, 0);
  std::vector<float> g(cells, 0.0f), full_g(cells, 0.0f);
  std::vector<int32_t> touched(cells, 0);
  std::size_t previous = 0;
  for (int scan = 0; scan < 4; ++scan) {
    Scan s;
    int32_t cell = any_cell(rng);
    for (int run = 0; run < 800; ++run) {
      if (u(rng) < 0.15f) s.add(-1, 0.0f);
      cell = u(rng) < 0.2f ? any_cell(rng) : (cell + 1) % cells;
      for (int j = length(rng); j > 0; --j) s.add(cell, 0.3f * u(rng) - 0.15f + 0.02f * static_cast<float>(scan));
    }
    std::vector<float> min_z(cells, std::numeric_limits<float>::infinity());
    for (std::size_t i = 0; i < s.pixel_cell.size(); ++i) {
      if (s.pixel_cell[i] >= 0) min_z[static_cast<std::size_t>(s.pixel_cell[i])] = std::min(min_z[static_cast<std::size_t>(s.pixel_cell[i])], s.z[i]);
    }
    std::vector<uint8_t> state(cells, 0);
    for (int c = 0; c < cells; ++c) state[static_cast<std::size_t>(c)] = u(rng) < 0.8f ? kGroundCell : kObstacleCell;
    init_reference(s.view(), s.pixel_cell, state, min_z, params, full_count, full_g);
    previous = init_reference_touched(s.view(), s.pixel_cell, state, min_z, params, low_count, g, touched, previous);
    EXPECT_TRUE(same_bits(g, full_g)) << "scan " << scan;
    EXPECT_EQ(low_count, full_count);
    // The touched cells: those with a low point, in the order of their first low point.
    std::vector<int32_t> first_order;
    std::vector<bool> seen(cells, false);
    for (std::size_t i = 0; i < s.pixel_cell.size(); ++i) {
      const int32_t c = s.pixel_cell[i];
      if (c < 0 || state[static_cast<std::size_t>(c)] != kGroundCell || seen[static_cast<std::size_t>(c)]) continue;
      if (!(s.z[i] - min_z[static_cast<std::size_t>(c)] < params.low_band_m)) continue;
      seen[static_cast<std::size_t>(c)] = true;
      first_order.push_back(c);
    }
    EXPECT_EQ(std::vector<int32_t>(touched.begin(), touched.begin() + static_cast<std::ptrdiff_t>(previous)), first_order);
    EXPECT_GT(previous, 100u);
  }
}

TEST(GroundReferenceRuns, ACellWithMoreLowPointsThanTheCountHoldsSaturates) {
  // Cell 5 met in 800 runs of 100 low points (80 000 > 65 535), split by single pixels of cell 6 and of no cell.
  const GroundModelParams params;
  Scan s;
  for (int run = 0; run < 800; ++run) {
    for (int j = 0; j < 100; ++j) s.add(5, 0.01f * static_cast<float>(j % 3));
    s.add(run % 2 == 0 ? 6 : -1, 0.0f);
  }
  std::vector<float> min_z(16, 0.0f);
  std::vector<uint8_t> state(16, kGroundCell);
  std::vector<uint16_t> low_count(16, 0), full_count(16, 0);
  std::vector<float> g(16, 0.0f), full_g(16, 0.0f);
  std::vector<int32_t> touched(16, 0);
  init_reference(s.view(), s.pixel_cell, state, min_z, params, full_count, full_g);
  EXPECT_EQ(init_reference_touched(s.view(), s.pixel_cell, state, min_z, params, low_count, g, touched, 0), 2u);
  EXPECT_EQ(low_count[5], 65535);
  EXPECT_EQ(low_count, full_count);
  EXPECT_TRUE(same_bits(g, full_g));
}

}  // namespace
}  // namespace drivable::pipeline
