// road_input_labels against its contract, pixel by pixel, on random labels and cells (every length, so the vector
// blocks and the scalar tail both run).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "pipeline/stages/road_candidates.h"

namespace drivable::pipeline {
namespace {

TEST(RoadInputLabels, OutsideTheMapIsNoneAndGroundOnAStepCellIsObstacle) {
  std::mt19937 rng(11);
  constexpr int kCells = 50;
  std::uniform_int_distribution<int> cell_of(-3, kCells - 1);  // about one pixel in eighteen outside the map
  std::uniform_int_distribution<int> label_of(0, 3);
  std::bernoulli_distribution step(0.3);
  int changed = 0;
  for (std::size_t n : {0u, 1u, 15u, 16u, 17u, 33u, 250u, 1003u}) {
    std::vector<int32_t> cell(n);
    std::vector<uint8_t> label(n), step_cell(kCells), out(n, 9);
    for (auto& c : cell) c = cell_of(rng);
    for (auto& l : label) l = static_cast<uint8_t>(label_of(rng));
    for (auto& s : step_cell) s = step(rng) ? 1 : 0;
    road_input_labels(cell, label, step_cell, out);
    for (std::size_t i = 0; i < n; ++i) {
      uint8_t want = label[i];
      if (cell[i] < 0) {
        want = static_cast<uint8_t>(PointLabel::kNone);
      } else if (label[i] == static_cast<uint8_t>(PointLabel::kGround) && step_cell[static_cast<std::size_t>(cell[i])]) {
        want = static_cast<uint8_t>(PointLabel::kObstacle);
      }
      ASSERT_EQ(out[i], want) << "pixel " << i << " of " << n;
      changed += want != label[i] ? 1 : 0;
    }
  }
  EXPECT_GT(changed, 0);  // both rules fired
}

}  // namespace
}  // namespace drivable::pipeline
