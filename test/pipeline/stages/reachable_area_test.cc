// Reachable area (Section 3.1): line mask, obstacle closing at d_th, forward flood fill, up/downsampling, on tiny
// hand-drawn grids.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "pipeline/stages/reachable_area.h"

namespace drivable::pipeline {
namespace {

// Rows are given top = highest row index (forward), like a map; '#' = set.
std::vector<uint8_t> parse(const std::vector<std::string>& rows) {
  const int n = static_cast<int>(rows.size());
  std::vector<uint8_t> out;
  for (int r = 0; r < n; ++r) {
    for (char ch : rows[static_cast<std::size_t>(n - 1 - r)]) out.push_back(ch == '#' ? 1 : 0);
  }
  return out;
}

std::string render(const std::vector<uint8_t>& v, int rows, int cols) {
  std::string s;
  for (int r = rows - 1; r >= 0; --r) {
    for (int c = 0; c < cols; ++c) s += v[static_cast<std::size_t>(r * cols + c)] ? '#' : '.';
    s += '\n';
  }
  return s;
}

// forward_flood_fill into fresh buffers: the reached cells; `filled` (when given) gets the count it returned.
std::vector<uint8_t> flood(const std::vector<uint8_t>& mask, const std::vector<uint8_t>& closed, const GridShape& g,
                           int* filled = nullptr) {
  std::vector<uint8_t> reach(g.cells());
  std::vector<int32_t> queue(g.cells());
  const int n = forward_flood_fill(mask, closed, g, queue, reach);
  if (filled != nullptr) *filled = n;
  return reach;
}

TEST(ReachableArea, ForwardFloodFillStopsAtObstaclesAndDoesNotWrapBehindThem) {
  // 7 x 7, vehicle at (1, 3). A wall across row 4 from column 1 to 5. The fill may not step closer to the vehicle,
  // so the cells straight behind the wall (rows 5-6, columns 2-4) stay out even though the sides are open.
  const GridShape g{7, 7, 0.4f, 1, 3};
  const std::vector<uint8_t> closed = parse({
      ".......",
      ".......",
      ".#####.",
      ".......",
      ".......",
      ".......",
      ".......",
  });
  const std::vector<uint8_t> mask(g.cells(), 1);
  EXPECT_EQ(render(flood(mask, closed, g), 7, 7),
            "#.....#\n"
            "#.....#\n"
            "#.....#\n"
            "#######\n"
            "#######\n"
            "#######\n"
            "#######\n");
}

TEST(ReachableArea, FloodFillStaysInsideTheMask) {
  const GridShape g{5, 5, 0.4f, 0, 2};
  const std::vector<uint8_t> mask = parse({
      "..#..",
      "..#..",
      ".###.",
      ".###.",
      "..#..",
  });
  const std::vector<uint8_t> closed(g.cells(), 0);
  int filled = 0;
  EXPECT_EQ(flood(mask, closed, g, &filled), mask);
  EXPECT_EQ(filled, 9);
}

TEST(ReachableArea, ObstaclesCloserThanDthAreJoinedByALine) {
  // d_th = 4 cells (1.6 m at 0.4 m). Cells (2,1) and (2,4) are 3 apart: joined by (2,2), (2,3).
  // Cells (2,4) and (2,9) are 5 apart: not joined.
  const GridShape g{5, 11, 0.4f, 0, 0};
  const std::vector<uint8_t> obstacle = parse({
      "...........",
      "...........",
      ".#..#....#.",
      "...........",
      "...........",
  });
  std::vector<uint8_t> visited(g.cells()), closed(g.cells());
  std::vector<int32_t> queue(g.cells());
  const auto offsets = disc_offsets(4.0f);
  const int clusters = close_obstacles(obstacle, g, offsets, visited, queue, closed);
  EXPECT_EQ(clusters, 2);
  EXPECT_EQ(render(closed, 5, 11),
            "...........\n"
            "...........\n"
            ".####....#.\n"
            "...........\n"
            "...........\n");
}

TEST(ReachableArea, DiscOffsetsAreStrictlyInsideTheRadius) {
  const auto offsets = disc_offsets(2.0f);
  // dr^2 + dc^2 < 4, excluding (0,0): the 8-neighbourhood only (distance 2 itself is excluded).
  EXPECT_EQ(offsets.size(), 8u);
}

TEST(ReachableArea, LineMaskCoversCellsBetweenTheVehicleAndGroundCells) {
  // 9 x 9, vehicle cell (4, 4). One ground cell far ahead at (8, 4): the cells straight ahead are in the mask,
  // cells at the side are not.
  const GridShape g{9, 9, 0.4f, 4, 4};
  PolarLut lut;
  lut.build(g, 360);
  std::vector<uint8_t> ground(g.cells(), 0), mask(g.cells());
  std::vector<float> boundary(360);
  ground[static_cast<std::size_t>(g.index(8, 4))] = 1;
  line_mask(ground, lut, boundary, mask);
  for (int r = 5; r <= 8; ++r) EXPECT_EQ(mask[static_cast<std::size_t>(g.index(r, 4))], 1) << r;
  EXPECT_EQ(mask[static_cast<std::size_t>(g.index(4, 8))], 0);
  EXPECT_EQ(mask[static_cast<std::size_t>(g.index(0, 4))], 0);
}

TEST(ReachableArea, ClosingFillsOneCellHolesAndKeepsTheBorder) {
  std::vector<uint8_t> m = parse({
      "#####",
      "##.##",
      "#####",
  });
  std::vector<uint8_t> scratch(m.size());
  close_mask(m, 3, 5, scratch);
  EXPECT_EQ(m, std::vector<uint8_t>(15, 1));
}

TEST(ReachableArea, DownAndUpSampling) {
  const GridShape full{4, 4, 0.2f, 2, 2};
  const GridShape half = full.half();
  std::vector<uint8_t> f(full.cells(), 0), h(half.cells()), back(full.cells());
  f[static_cast<std::size_t>(full.index(3, 0))] = 1;
  downsample_any(f, full, h, half);
  EXPECT_EQ(h, (std::vector<uint8_t>{0, 0, 1, 0}));
  upsample(h, half, back, full);
  EXPECT_EQ(back[static_cast<std::size_t>(full.index(2, 1))], 1);
  EXPECT_EQ(back[static_cast<std::size_t>(full.index(0, 0))], 0);
}

TEST(ReachableArea, EdgesGrowBackIntoFreeCellsOfObstacleHalfCellsButNotAcrossClosingLines) {
  // E16. Full 6 x 6, half 3 x 3; the fill reached half column 0. Half cell (1, 1) is closed by one obstacle cell,
  // full (2, 3); half cell (0, 1) is a closing line; half cell (2, 1) is free. Two passes win back two full cells
  // beside the fill, except the obstacle cell and the closing line.
  const GridShape full{6, 6, 0.2f, 0, 0};
  const GridShape half = full.half();
  std::vector<uint8_t> reach(full.cells(), 0), mask(full.cells(), 1), blocked(full.cells(), 0),
      scratch(grow_edges_scratch(full));
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 2; ++c) reach[static_cast<std::size_t>(full.index(r, c))] = 1;
  blocked[static_cast<std::size_t>(full.index(2, 3))] = 1;
  std::vector<uint8_t> closed(half.cells(), 0), obstacle(half.cells(), 0);
  closed[static_cast<std::size_t>(half.index(1, 1))] = obstacle[static_cast<std::size_t>(half.index(1, 1))] = 1;
  closed[static_cast<std::size_t>(half.index(0, 1))] = 1;
  grow_reachable_edges(reach, mask, blocked, closed, obstacle, full, half, 2, scratch);
  EXPECT_EQ(render(reach, 6, 6),
            "####..\n"
            "####..\n"
            "####..\n"
            "###...\n"
            "##....\n"
            "##....\n");
}

}  // namespace
}  // namespace drivable::pipeline
