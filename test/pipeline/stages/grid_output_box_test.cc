// The output grid written on boxes (write_output_grid_boxes, grid_output.h) against write_output_grid on a fresh grid:
// one OutputGrid reused over scans whose perception buffers are set in different boxes (at the grid's edges too,
// empty, unknown) must match bit for bit, and the grid stage must keep that over a pool of stale frames.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "pipeline/stages/grid_output.h"
#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/perception.h"

namespace drivable::pipeline {
namespace {

bool in_box(const CellBox& b, int r, int c) { return !b.empty() && r >= b.row0 && r < b.row1 && c >= b.col0 && c < b.col1; }

config::Config small_grid() {
  config::Config config;
  config.grid.rows = 37, config.grid.cols = 53, config.grid.cell_m = 0.2, config.grid.vehicle_row = 10,
  config.grid.vehicle_col = 26;
  return config;
}

const std::array<CellBox, 6> kBoxes{{{5, 20, 9, 30}, {0, 12, 0, 8}, {30, 37, 45, 53}, {0, 37, 0, 53}, {3, 4, 50, 53}, {}}};

// Fills every buffer the output reads inside its box (random values, empty outside) and records the boxes.
void fill_buffers(PerceptionBuffers& b, int scan, std::mt19937& rng) {
  const auto pick = [&](int k) { return kBoxes[static_cast<std::size_t>(scan * 5 + k) % kBoxes.size()]; };
  const CellBox cells = pick(0), counts = pick(1), ground = pick(2), fused = pick(3);
  std::uniform_int_distribution<int> byte(0, 3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const GridShape& g = b.grid;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const auto i = static_cast<std::size_t>(g.index(r, c));
      b.cell_state[i] = in_box(cells, r, c) ? static_cast<uint8_t>(byte(rng) % 3) : uint8_t{0};
      b.cell_ground_points[i] = in_box(counts, r, c) && byte(rng) == 0 ? uint16_t{2} : uint16_t{0};
      b.obstacle_cell[i] = in_box(counts, r, c) && byte(rng) == 0 ? uint8_t{1} : uint8_t{0};
      b.step_cell[i] = in_box(ground, r, c) && byte(rng) == 0 ? uint8_t{1} : uint8_t{0};
      b.ground_g[i] = in_box(ground, r, c) && byte(rng) != 0 ? 100.0f + 50.0f * u(rng) : 0.0f;
      const bool drivable = in_box(fused, r, c) && byte(rng) != 0;
      b.drivable[i] = drivable ? uint8_t{1} : uint8_t{0};
      b.drivable_probability[i] = in_box(fused, r, c) ? u(rng) : 0.0f;
    }
  b.cell_box = cells, b.count_box = counts, b.ground_box = ground, b.fused_box = fused;
  // Every fourth scan one box unknown: the whole grid is written.
  b.cell_box_known = scan % 4 != 1;
  b.count_box_known = b.ground_box_known = true;
  b.fused_box_known = scan % 4 != 3;
}

void expect_same_grid(const OutputGrid& want, const OutputGrid& got, int scan) {
  EXPECT_EQ(want.cls, got.cls) << "scan " << scan;
  EXPECT_EQ(std::memcmp(want.confidence.data(), got.confidence.data(), want.confidence.size() * sizeof(float)), 0)
      << "scan " << scan;
  EXPECT_EQ(std::memcmp(want.height_m.data(), got.height_m.data(), want.height_m.size() * sizeof(float)), 0)
      << "scan " << scan;
}

TEST(GridOutputBoxes, ClassesBoxIsTheUnionOfTheKnownBoxesOrTheWholeGrid) {
  const config::Config config = small_grid();
  PerceptionBuffers b;
  b.allocate(config, 4, 8, 1);
  b.cell_box = {5, 9, 10, 12}, b.count_box = {6, 8, 3, 4}, b.ground_box = {}, b.fused_box = {20, 22, 11, 30};
  b.cell_box_known = b.count_box_known = b.ground_box_known = b.fused_box_known = true;
  const CellBox u = output_classes_box(b);
  EXPECT_EQ(u.row0, 5);
  EXPECT_EQ(u.row1, 22);
  EXPECT_EQ(u.col0, 3);
  EXPECT_EQ(u.col1, 30);
  b.fused_box_known = false;
  const CellBox w = output_classes_box(b);
  EXPECT_EQ(w.row1 - w.row0, b.grid.rows);
  EXPECT_EQ(w.col1 - w.col0, b.grid.cols);
}

TEST(GridOutputBoxes, BoxesOverScansEqualTheWholeGridOnAFreshGrid) {
  const config::Config config = small_grid();
  PerceptionBuffers b;
  b.allocate(config, 4, 8, 1);
  OutputGrid part;
  part.allocate(config.grid);
  const CellBox whole = CellBox::whole(b.grid);
  OutputBoxes previous{whole, whole};
  std::mt19937 rng(5);
  int classified = 0;
  for (int scan = 0; scan < 16; ++scan) {
    fill_buffers(b, scan, rng);
    OutputGrid full;
    full.allocate(config.grid);
    write_output_grid(b, 5.0f, full);
    previous = write_output_grid_boxes(b, 5.0f, previous, part);
    expect_same_grid(full, part, scan);
    for (uint8_t c : full.cls) classified += c != 0;
  }
  EXPECT_GT(classified, 2000);  // the scans did classify cells
}

TEST(GridOutputBoxes, StageOnAPoolOfStaleFramesEqualsTheWholeGrid) {
  const config::Config config = small_grid();
  GridStage stage(config);
  std::array<Frame, 3> pool;
  for (Frame& f : pool) f.allocate(config, 4, 8, 1);
  std::mt19937 rng(9);
  for (int scan = 0; scan < 12; ++scan) {
    Frame& f = pool[static_cast<std::size_t>(scan) % pool.size()];
    fill_buffers(f.perception, scan, rng);
    stage.process(f);
    OutputGrid full;
    full.allocate(config.grid);
    write_output_grid(f.perception, static_cast<float>(config.perception.ground_height_limit_m), full);
    expect_same_grid(full, f.grid, scan);
    EXPECT_TRUE(f.perception.output_box_known);
  }
}

}  // namespace
}  // namespace drivable::pipeline
