// road_candidates (Eqs. 8-9) written pixel by pixel from the contract in road_candidates.h, for tests that compare
// the fast paths of road_candidates.cc with it: the neighbours are searched column by column, and s_d / s_a come from
// beam_smoothness (the one-pixel formulas). Slow and allocating; test code only.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <span>
#include <vector>

#include "pipeline/stages/road_candidates.h"

namespace drivable::test {

using pipeline::beam_smoothness;
using pipeline::kEq8ReachM;
using pipeline::PointLabel;
using pipeline::PointsView;
using pipeline::Smoothness;
using pipeline::SmoothnessParams;
using pipeline::kMaxSmoothnessNeighbours;

inline std::vector<uint8_t> reference_road_candidates(const PointsView& p, std::span<const uint8_t> label, int rows,
                                                      int cols, std::span<const float> s_dth,
                                                      std::span<const int32_t> stride, const SmoothnessParams& params) {
  constexpr auto kGround = static_cast<uint8_t>(PointLabel::kGround);
  constexpr auto kObstacle = static_cast<uint8_t>(PointLabel::kObstacle);
  constexpr auto kNone = static_cast<uint8_t>(PointLabel::kNone);
  const float max_slope = std::tan(params.max_slope_deg * (std::numbers::pi_v<float> / 180.0f));
  const auto at = [&](int row, int c) { return static_cast<std::size_t>(row * cols + ((c % cols) + cols) % cols); };
  const auto steep = [&](std::size_t a, std::size_t b) {
    const float dx = p.x[a] - p.x[b], dy = p.y[a] - p.y[b];
    return std::fabs(p.z[a] - p.z[b]) > max_slope * std::sqrt(dx * dx + dy * dy) + params.slope_tolerance_m;
  };
  std::vector<uint8_t> out(static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols), 0);
  for (int row = 0; row < rows; ++row) {
    const int step = stride.empty() ? 1 : stride[static_cast<std::size_t>(row)];
    const int span = params.neighbours * step;
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = at(row, c);
      if (label[i] != kGround) continue;
      const uint8_t up = row + 1 < rows ? label[at(row + 1, c)] : kNone;
      const uint8_t down = row > 0 ? label[at(row - 1, c)] : kNone;
      const auto blocks = [&](uint8_t l, std::size_t j) {
        const float dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        return l == kObstacle && dx * dx + dy * dy + dz * dz <= kEq8ReachM * kEq8ReachM;
      };
      if ((row + 1 < rows && blocks(up, at(row + 1, c))) || (row > 0 && blocks(down, at(row - 1, c))) ||
          blocks(label[at(row, c - 1)], at(row, c - 1)) || blocks(label[at(row, c + 1)], at(row, c + 1))) {
        continue;
      }
      if ((up == kGround && steep(i, at(row + 1, c))) || (down == kGround && steep(i, at(row - 1, c)))) continue;
      // Each neighbour is the nearest ground point at least `step` columns beyond the previous one (the pixel
      // first), within `span` columns of the pixel, at most params.neighbours per side (never the pixel itself).
      std::vector<int32_t> left, right;
      for (int dir : {-1, 1}) {
        auto& side = dir < 0 ? left : right;
        int last = 0;
        for (int d = 1; d <= span && d < cols && static_cast<int>(side.size()) < params.neighbours; ++d) {
          if (d - last < step || label[at(row, c + dir * d)] != kGround) continue;
          side.push_back(static_cast<int32_t>(at(row, c + dir * d)));
          last = d;
        }
      }
      const Smoothness s = beam_smoothness(p, static_cast<int32_t>(i), left, right);
      if (s.s_d < s_dth[static_cast<std::size_t>(row)] && s.s_a < params.angle_threshold_rad) out[i] = 1;
    }
  }
  return out;
}

}  // namespace drivable::test
