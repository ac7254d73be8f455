// project_points_box with each kernel (elevation_map.h, the overload with FrontSimd): the pixel cells, the per-cell
// min / max / count and the occupied box are those of project_points (the whole-grid reset) bit for bit, on points
// at cell borders, outside the grid, non-finite, and counts that are not multiples of 4 or 8, over several scans
// into the same buffers (each clearing the box the last one left).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "pipeline/stages/elevation_map.h"

namespace drivable::pipeline {
namespace {

struct Points {
  std::vector<float> x, y, z, range;
  [[nodiscard]] PointsView view() const { return PointsView{x, y, z, range}; }
};

Points scan(unsigned seed, int n, float spread_m) {
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
  constexpr float kInf = std::numeric_limits<float>::infinity();
  Points p;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-spread_m, spread_m), h(-2.0f, 3.0f), share(0.0f, 1.0f);
  for (int i = 0; i < n; ++i) {
    const float s = share(rng);
    p.x.push_back(s < 0.02f ? 0.2f * static_cast<float>(i % 9 - 4) : u(rng));  // some exactly on cell borders
    p.y.push_back(u(rng));
    p.z.push_back(s < 0.01f ? kNan : h(rng));
    p.range.push_back(s < 0.1f ? 0.0f : s < 0.11f ? kNan : 7.0f);
  }
  for (float v : {kNan, kInf, -kInf, -0.0f, 1e9f, -3e9f, std::nextafter(0.0f, -1.0f)}) {
    p.x.push_back(v), p.y.push_back(1.0f), p.z.push_back(0.5f), p.range.push_back(1.0f);
    p.x.push_back(1.0f), p.y.push_back(v), p.z.push_back(0.5f), p.range.push_back(1.0f);
  }
  return p;
}

struct Stats {
  std::vector<float> min_z, max_z;
  std::vector<uint16_t> points;
  explicit Stats(std::size_t cells)
      : min_z(cells, std::numeric_limits<float>::infinity()), max_z(cells, -std::numeric_limits<float>::infinity()),
        points(cells, 0) {}
  [[nodiscard]] CellStats view() { return CellStats{min_z, max_z, points}; }
};

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(ElevationKernels, EveryKernelBinsAsTheWholeGridProjection) {
  const GridShape grid{60, 90, 0.2f, 25, 45};
  Stats base(grid.cells()), wide(grid.cells());
  CellBox base_box = CellBox::whole(grid), wide_box = CellBox::whole(grid);
  // Scans of shrinking and growing extent, so every scan clears a box the previous scan left.
  const std::vector<std::pair<int, float>> scans{{5003, 14.0f}, {1001, 3.0f}, {9, 20.0f}, {4000, 6.0f}, {0, 1.0f}};
  for (std::size_t k = 0; k < scans.size(); ++k) {
    SCOPED_TRACE(testing::Message() << "scan " << k);
    const Points p = scan(static_cast<unsigned>(k + 1), scans[k].first, scans[k].second);
    Stats want(grid.cells());
    std::vector<int32_t> want_cell(p.x.size(), 7), base_cell(p.x.size(), 7), wide_cell(p.x.size(), 7);
    const int want_inside = project_points(p.view(), grid, want_cell, want.view());
    CellBox want_box;  // the bounding box of the cells hit
    {
      int r0 = grid.rows, r1 = -1, c0 = grid.cols, c1 = -1;
      for (int32_t cell : want_cell) {
        if (cell < 0) continue;
        r0 = std::min(r0, cell / grid.cols), r1 = std::max(r1, cell / grid.cols);
        c0 = std::min(c0, cell % grid.cols), c1 = std::max(c1, cell % grid.cols);
      }
      if (r1 >= 0) want_box = CellBox{r0, r1 + 1, c0, c1 + 1};
    }
    CellBox got_base, got_wide;
    EXPECT_EQ(project_points_box(p.view(), grid, base_cell, base.view(), base_box, got_base, FrontSimd::kBaseline),
              want_inside);
    EXPECT_EQ(project_points_box(p.view(), grid, wide_cell, wide.view(), wide_box, got_wide, FrontSimd::kAvx2),
              want_inside);
    EXPECT_EQ(base_cell, want_cell);
    EXPECT_EQ(wide_cell, want_cell);
    for (Stats* s : {&base, &wide}) {
      EXPECT_TRUE(same_bits(s->min_z, want.min_z));
      EXPECT_TRUE(same_bits(s->max_z, want.max_z));
      EXPECT_EQ(s->points, want.points);
    }
    for (const CellBox& b : {got_base, got_wide}) {
      EXPECT_EQ(b.empty(), want_box.empty());
      if (!want_box.empty()) {
        EXPECT_EQ(b.row0, want_box.row0);
        EXPECT_EQ(b.row1, want_box.row1);
        EXPECT_EQ(b.col0, want_box.col0);
        EXPECT_EQ(b.col1, want_box.col1);
      }
    }
    if (scans[k].first > 1000) {
      EXPECT_GT(want_inside, scans[k].first / 5);
    }
    base_box = got_base, wide_box = got_wide;
  }
}

}  // namespace
}  // namespace drivable::pipeline
