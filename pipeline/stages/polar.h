// Polar helpers shared by the road-area and reachable-area stages: a fast azimuth and a per-cell lookup table of
// azimuth bin and distance from the vehicle origin, so that "inside a star-shaped area" is two loads per cell.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "pipeline/stages/perception_buffers.h"

namespace drivable::pipeline {

// atan2 with an error below 0.0015 rad (about 0.09 degrees): the polynomial approximation of atan on [-1, 1]
// by Rajan, Wang, Inkol (2006), "Efficient approximations for the arctangent function", folded to all octants.
[[nodiscard]] inline float fast_atan2(float y, float x) noexcept {
  constexpr float kPi = std::numbers::pi_v<float>;
  const float ax = std::fabs(x), ay = std::fabs(y);
  if (ax == 0.0f && ay == 0.0f) return 0.0f;
  const bool swap = ay > ax;
  const float z = swap ? ax / ay : ay / ax;
  float a = kPi / 4.0f * z - z * (z - 1.0f) * (0.2447f + 0.0663f * z);
  if (swap) a = kPi / 2.0f - a;
  if (x < 0.0f) a = kPi - a;
  return y < 0.0f ? -a : a;
}

// Azimuth bin of a direction: bins of 360 / bins degrees counted from the +x axis towards +y.
[[nodiscard]] inline int azimuth_bin(float y, float x, int bins) noexcept {
  constexpr float kTwoPi = 2.0f * std::numbers::pi_v<float>;
  float a = fast_atan2(y, x);
  if (a < 0.0f) a += kTwoPi;
  const int b = static_cast<int>(a * (static_cast<float>(bins) / kTwoPi));
  return b >= bins ? bins - 1 : b;
}

// Per cell of a grid: its azimuth bin, the distance of its centre from the vehicle origin (metres), and how many bins
// the cell spans on each side of its centre bin (its half diagonal seen from the origin).
struct PolarLut {
  int bins = 0;
  std::vector<uint16_t> bin;
  std::vector<uint16_t> half_span;
  std::vector<float> distance_m;

  void build(const GridShape& grid, int bins_) {
    bins = bins_;
    bin.resize(grid.cells());
    half_span.resize(grid.cells());
    distance_m.resize(grid.cells());
    const float bin_rad = 2.0f * std::numbers::pi_v<float> / static_cast<float>(bins);
    const float half_diagonal = grid.cell_m * 0.5f * std::numbers::sqrt2_v<float>;
    for (int r = 0; r < grid.rows; ++r) {
      for (int c = 0; c < grid.cols; ++c) {
        const float x = grid.centre_x(r), y = grid.centre_y(c);
        const auto i = static_cast<std::size_t>(grid.index(r, c));
        bin[i] = static_cast<uint16_t>(azimuth_bin(y, x, bins));
        distance_m[i] = std::sqrt(x * x + y * y);
        const float half_angle = distance_m[i] > half_diagonal ? std::asin(half_diagonal / distance_m[i])
                                                               : std::numbers::pi_v<float>;
        half_span[i] = static_cast<uint16_t>(std::min(bins / 2, static_cast<int>(std::ceil(half_angle / bin_rad))));
      }
    }
  }
};

}  // namespace drivable::pipeline
