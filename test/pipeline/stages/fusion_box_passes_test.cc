// The fusion passes restricted to a box of cells (fusion.h) against their whole-grid versions: with inputs that are
// 0 outside a box (at the grid's edges too, empty boxes, widths that are not a multiple of sixteen), a box pass must
// give the whole-grid result inside its box, write nothing outside it, and the whole-grid result must be 0 there.
// Also the fusion stage on a pool of frames that carry older scans' buffers against the whole-grid functions.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <random>
#include <vector>

#include "pipeline/stages/fusion.h"
#include "pipeline/stages/perception.h"

namespace drivable::pipeline {
namespace {

constexpr uint8_t kUntouched = 9;  // a value no pass writes

bool in_box(const CellBox& b, int r, int c) { return !b.empty() && r >= b.row0 && r < b.row1 && c >= b.col0 && c < b.col1; }

// Set cells (share `density`) inside `box`, 0 outside.
std::vector<uint8_t> area_in_box(const GridShape& g, const CellBox& box, unsigned seed, double density) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution set(density);
  std::vector<uint8_t> v(g.cells(), 0);
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c)
      if (in_box(box, r, c) && set(rng)) v[static_cast<std::size_t>(g.index(r, c))] = 1;
  return v;
}

const GridShape kGrid{41, 70, 0.2f, 12, 35};
const std::array<CellBox, 7> kBoxes{{{5, 20, 9, 30}, {0, 12, 0, 8}, {30, 41, 45, 70}, {0, 41, 0, 70}, {3, 4, 50, 53},
                                     {10, 30, 17, 50}, {}}};

TEST(FusionBoxPasses, SetCellsBoxIsTheBoundingBoxOfEitherBufferInsideWithin) {
  unsigned seed = 1;
  for (const CellBox& box : kBoxes) {
    for (const double density : {0.002, 0.05, 0.5}) {
      const std::vector<uint8_t> a = area_in_box(kGrid, box, ++seed, density);
      const CellBox narrow{box.row0, box.row1, box.col0, std::min(box.col1, box.col0 + 5)};
      const std::vector<uint8_t> b = area_in_box(kGrid, narrow, ++seed, density);
      for (const CellBox within : {CellBox::whole(kGrid), CellBox{4, 25, 10, 60}}) {
        CellBox expect{kGrid.rows, -1, kGrid.cols, -1};
        for (int r = 0; r < kGrid.rows; ++r)
          for (int c = 0; c < kGrid.cols; ++c) {
            const auto i = static_cast<std::size_t>(kGrid.index(r, c));
            if (!in_box(within, r, c) || (a[i] | b[i]) == 0) continue;
            expect.row0 = std::min(expect.row0, r), expect.row1 = std::max(expect.row1, r + 1);
            expect.col0 = std::min(expect.col0, c), expect.col1 = std::max(expect.col1, c + 1);
          }
        const CellBox got = set_cells_box(a, b, kGrid, within);
        if (expect.row1 < 0) {
          EXPECT_TRUE(got.empty());
          continue;
        }
        EXPECT_EQ(got.row0, expect.row0);
        EXPECT_EQ(got.row1, expect.row1);
        EXPECT_EQ(got.col0, expect.col0);
        EXPECT_EQ(got.col1, expect.col1);
      }
    }
  }
  EXPECT_TRUE(set_cells_box(std::vector<uint8_t>(kGrid.cells(), 1), {}, kGrid, CellBox{}).empty());
}

TEST(FusionBoxPasses, MovedBoxHoldsEveryMovedCellAndEqualsTheWholeGrid) {
  // Still, small, large turn, nearly a right angle, and off the grid.
  const std::array<PlanarMotion, 5> motions{
      {{0.0, 0.0, 0.0}, {0.7, -0.3, 0.02}, {-1.3, 0.9, -0.4}, {0.1, 0.0, 1.5}, {30.0, 0.0, 0.0}}};
  unsigned seed = 20;
  int nonzero = 0;
  for (const CellBox& box : kBoxes) {
    const std::vector<uint8_t> previous = area_in_box(kGrid, box, ++seed, 0.6);
    const CellBox set = set_cells_box(previous, {}, kGrid, CellBox::whole(kGrid));
    for (const PlanarMotion& m : motions) {
      std::vector<uint8_t> whole(kGrid.cells(), kUntouched), part(kGrid.cells(), kUntouched);
      move_previous(previous, kGrid, m, whole);
      const CellBox written = move_previous_box(previous, kGrid, m, set, part);
      for (int r = 0; r < kGrid.rows; ++r)
        for (int c = 0; c < kGrid.cols; ++c) {
          const auto i = static_cast<std::size_t>(kGrid.index(r, c));
          nonzero += whole[i] != 0;
          if (in_box(written, r, c)) {
            ASSERT_EQ(part[i], whole[i]) << r << "," << c;
          } else {
            ASSERT_EQ(part[i], kUntouched) << r << "," << c;
            ASSERT_EQ(whole[i], 0) << r << "," << c;
          }
        }
    }
  }
  EXPECT_GT(nonzero, 1000);  // the areas did land on the grid
}

TEST(FusionBoxPasses, BayesAndVoteOnTheBoxEqualTheWholeGrid) {
  const Posteriors post = [] {
    Posteriors p = Posteriors::uniform(0.7);
    p.p[0][0] = {0.61, 0.39};
    p.p[2][1] = {0.22, 0.78};
    return p;
  }();
  unsigned seed = 40;
  for (const CellBox& box : kBoxes) {
    const std::vector<uint8_t> m1 = area_in_box(kGrid, box, ++seed, 0.4), m2 = area_in_box(kGrid, box, ++seed, 0.3),
                               m3 = area_in_box(kGrid, box, ++seed, 0.5);
    std::vector<uint8_t> d_whole(kGrid.cells(), kUntouched), d_part(kGrid.cells(), kUntouched);
    std::vector<float> p_whole(kGrid.cells(), -1.0f), p_part(kGrid.cells(), -1.0f);
    FusionCounts whole, part;
    bayes_decide(m1, m2, m3, post, 1.3, d_whole, p_whole, whole);
    bayes_decide_box(m1, m2, m3, kGrid, box, post, 1.3, d_part, p_part, part);
    EXPECT_EQ(part.candidates, whole.candidates);
    EXPECT_EQ(part.drivable, whole.drivable);
    EXPECT_EQ(part.in_drivable, whole.in_drivable);
    EXPECT_EQ(part.in_other, whole.in_other);
    std::vector<uint8_t> v_whole(kGrid.cells(), kUntouched), v_part(kGrid.cells(), kUntouched);
    std::vector<float> vp_whole(kGrid.cells(), -1.0f), vp_part(kGrid.cells(), -1.0f);
    vote_decide(m1, m2, m3, 2, v_whole, vp_whole);
    vote_decide_box(m1, m2, m3, kGrid, box, 2, v_part, vp_part);
    for (int r = 0; r < kGrid.rows; ++r)
      for (int c = 0; c < kGrid.cols; ++c) {
        const auto i = static_cast<std::size_t>(kGrid.index(r, c));
        if (in_box(box, r, c)) {
          ASSERT_EQ(d_part[i], d_whole[i]);
          ASSERT_EQ(std::memcmp(&p_part[i], &p_whole[i], sizeof(float)), 0);
          ASSERT_EQ(v_part[i], v_whole[i]);
          ASSERT_EQ(std::memcmp(&vp_part[i], &vp_whole[i], sizeof(float)), 0);
        } else {
          ASSERT_EQ(d_part[i], kUntouched);
          ASSERT_EQ(p_part[i], -1.0f);
          ASSERT_EQ(v_part[i], kUntouched);
          ASSERT_EQ(d_whole[i], 0);
          ASSERT_EQ(p_whole[i], 0.0f);
          ASSERT_EQ(v_whole[i], 0);
          ASSERT_EQ(vp_whole[i], 0.0f);
        }
      }
  }
}

// The fusion stage run on a pool of three frames whose buffers hold older scans' results, against the whole-grid
// functions on fresh buffers (the stage's computation before it kept boxes).
void stage_on_stale_pool_equals_whole_grid(config::FusionMethod method) {
  config::Config config;
  config.grid.rows = kGrid.rows, config.grid.cols = kGrid.cols, config.grid.cell_m = kGrid.cell_m,
  config.grid.vehicle_row = kGrid.vehicle_row, config.grid.vehicle_col = kGrid.vehicle_col;
  config.perception.fusion = method;
  FusionStage stage(config);
  std::array<Frame, 3> pool;
  for (Frame& f : pool) f.perception.allocate(config, 4, 8, 1);
  // The reference: the whole-grid passes in the stage's order.
  Posteriors current = Posteriors::uniform(FusionStage::kInitialRight);
  std::vector<Posteriors> history{current};
  const int window = std::clamp(config.perception.posterior_window, 1, FusionStage::kMaxWindow);
  std::size_t next = 1 % static_cast<std::size_t>(window);
  std::vector<uint8_t> previous(kGrid.cells(), 0), moved(kGrid.cells()), drivable(kGrid.cells());
  std::vector<float> probability(kGrid.cells());
  EgoPose previous_pose;
  unsigned seed = 70;
  int drivable_cells = 0;
  for (int scan = 0; scan < 14; ++scan) {
    Frame& f = pool[static_cast<std::size_t>(scan) % pool.size()];
    const CellBox road = kBoxes[static_cast<std::size_t>(scan) % kBoxes.size()];
    const CellBox reach = kBoxes[static_cast<std::size_t>(scan * 3 + 1) % kBoxes.size()];
    f.perception.road_area = area_in_box(kGrid, road, ++seed, 0.7);
    // Reachable where the road is (M4 agrees) and in a second box besides.
    f.perception.reachable = area_in_box(kGrid, reach, ++seed, 0.8);
    for (std::size_t i = 0; i < kGrid.cells(); ++i) f.perception.reachable[i] |= f.perception.road_area[i];
    f.pose = EgoPose{};
    f.pose.valid = scan != 5;  // one scan without a pose: M1 is the previous area unmoved
    f.pose.x = 0.4 * scan, f.pose.y = 0.05 * scan, f.pose.yaw = 0.03 * scan;
    stage.process(f);

    if (scan > 0) {
      move_previous(previous, kGrid, PlanarMotion::between(previous_pose, f.pose), moved);
    } else {
      std::fill(moved.begin(), moved.end(), uint8_t{0});
    }
    if (method == config::FusionMethod::kBayes) {
      FusionCounts counts;
      bayes_decide(moved, f.perception.road_area, f.perception.reachable, current, config.perception.fusion_lambda,
                   drivable, probability, counts);
      const Posteriors estimate = estimate_posteriors(counts, config.perception.posterior_min, config.perception.posterior_max);
      if (history.size() < static_cast<std::size_t>(window)) history.resize(history.size() + 1);
      history[next] = estimate;
      next = (next + 1) % static_cast<std::size_t>(window);
      current = mean_posteriors(history);
    } else {
      vote_decide(moved, f.perception.road_area, f.perception.reachable, 2, drivable, probability);
    }
    previous = drivable;
    previous_pose = f.pose;

    ASSERT_EQ(f.perception.previous_moved, moved) << "scan " << scan;
    ASSERT_EQ(f.perception.drivable, drivable) << "scan " << scan;
    ASSERT_EQ(std::memcmp(f.perception.drivable_probability.data(), probability.data(), probability.size() * sizeof(float)), 0)
        << "scan " << scan;
    EXPECT_TRUE(f.perception.fused_box_known);
    drivable_cells += static_cast<int>(std::count(drivable.begin(), drivable.end(), uint8_t{1}));
  }
  EXPECT_GT(drivable_cells, 500);
}

TEST(FusionBoxPasses, BayesStageOnAPoolOfStaleFramesEqualsTheWholeGrid) {
  stage_on_stale_pool_equals_whole_grid(config::FusionMethod::kBayes);
}

TEST(FusionBoxPasses, VoteStageOnAPoolOfStaleFramesEqualsTheWholeGrid) {
  stage_on_stale_pool_equals_whole_grid(config::FusionMethod::kVote2);
}

}  // namespace
}  // namespace drivable::pipeline
