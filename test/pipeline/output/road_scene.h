// A synthetic drivable grid of a road scene for the size and speed figures of the grid stream: a straight road
// with sidewalks, building walls, parked cars, poles and trees, speckle noise, a 60 m sensing range and the
// shadows the obstacles cast as seen from the vehicle. Deterministic for a seed. Test code only.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "config/config.h"
#include "pipeline/stages/stage.h"

namespace drivable::test {

inline void make_road_scene(pipeline::OutputGrid& g, uint32_t seed, double noise_fraction = 0.005) {
  using pipeline::CellClass;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto at = [&](int r, int c) -> uint8_t& {
    return g.cls[static_cast<std::size_t>(r) * static_cast<std::size_t>(g.cols) + static_cast<std::size_t>(c)];
  };
  // Cell centre in metres, vehicle frame (x forward, y left).
  const auto x_of = [&](int r) { return (r - g.vehicle_row + 0.5) * g.cell_m; };
  const auto y_of = [&](int c) { return (c - g.vehicle_col + 0.5) * g.cell_m; };
  const double bend = (u(rng) - 0.5) * 0.004;  // slight curvature, 1/m
  const auto road_centre = [&](double x) { return bend * x * x; };

  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const double lateral = std::abs(y_of(c) - road_centre(x_of(r)));
      uint8_t v = static_cast<uint8_t>(CellClass::kGroundNotDrivable);
      if (lateral < 4.0) v = static_cast<uint8_t>(CellClass::kDrivable);
      else if (lateral > 7.0 && lateral < 7.4) v = static_cast<uint8_t>(CellClass::kObstacle);  // walls
      else if (lateral >= 7.4) v = static_cast<uint8_t>(CellClass::kUnknown);                 // inside buildings
      at(r, c) = v;
    }
  }
  const auto box = [&](double x0, double y0, double dx, double dy) {
    for (int r = 0; r < g.rows; ++r) {
      for (int c = 0; c < g.cols; ++c) {
        const double x = x_of(r), y = y_of(c);
        if (x >= x0 && x < x0 + dx && y >= y0 && y < y0 + dy) at(r, c) = static_cast<uint8_t>(CellClass::kObstacle);
      }
    }
  };
  for (int k = 0; k < 10; ++k) {  // parked and moving cars
    const double x = -40.0 + u(rng) * 100.0;
    const double side = u(rng) < 0.5 ? -1.0 : 1.0;
    box(x, road_centre(x) + side * (2.0 + u(rng) * 1.2) - 0.9, 4.5, 1.8);
  }
  for (int k = 0; k < 30; ++k) {  // poles and trees on the sidewalks
    const double x = -45.0 + u(rng) * 105.0;
    const double side = u(rng) < 0.5 ? -1.0 : 1.0;
    const double s = 0.2 + u(rng) * 0.8;
    box(x, road_centre(x) + side * (5.0 + u(rng) * 1.5), s, s);
  }
  for (auto& v : g.cls) {  // speckle: isolated false obstacles on observed ground
    if (v != static_cast<uint8_t>(CellClass::kUnknown) && u(rng) < noise_fraction) {
      v = static_cast<uint8_t>(CellClass::kObstacle);
    }
  }
  // Sensing range and shadows: per 0.25 degree azimuth bin, cells beyond the nearest obstacle are unknown.
  constexpr int kBins = 1440;
  constexpr double kRange = 60.0;
  std::vector<double> nearest(kBins, kRange);
  const auto bin_of = [&](double x, double y) {
    const double a = std::atan2(y, x) + std::numbers::pi;
    return std::min(kBins - 1, static_cast<int>(a / (2.0 * std::numbers::pi) * kBins));
  };
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      if (at(r, c) != static_cast<uint8_t>(CellClass::kObstacle)) continue;
      const double x = x_of(r), y = y_of(c);
      auto& n = nearest[static_cast<std::size_t>(bin_of(x, y))];
      n = std::min(n, std::hypot(x, y));
    }
  }
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const double x = x_of(r), y = y_of(c);
      const double d = std::hypot(x, y);
      if (d > nearest[static_cast<std::size_t>(bin_of(x, y))] + 0.4) at(r, c) = static_cast<uint8_t>(CellClass::kUnknown);
    }
  }
  for (std::size_t i = 0; i < g.cls.size(); ++i) {
    const bool known = g.cls[i] != static_cast<uint8_t>(CellClass::kUnknown);
    g.height_m[i] = known ? 0.01f * static_cast<float>(i % 7) : std::nanf("");
    g.confidence[i] = known ? (g.cls[i] == static_cast<uint8_t>(CellClass::kDrivable) ? 0.9f : 0.2f) : 0.0f;
  }
}

}  // namespace drivable::test
