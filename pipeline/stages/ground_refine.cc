#include "pipeline/stages/ground_refine.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace drivable::pipeline {
namespace {

constexpr auto kGround = static_cast<uint8_t>(PointLabel::kGround);
constexpr auto kObstacle = static_cast<uint8_t>(PointLabel::kObstacle);

// Lowest positive G in the (2 radius + 1)^2 window around (r, c), or +inf when there is none.
float window_floor(std::span<const float> g, int rows, int cols, int r, int c, int radius) noexcept {
  float lo = std::numeric_limits<float>::infinity();
  const int r0 = std::max(0, r - radius), r1 = std::min(rows - 1, r + radius);
  const int c0 = std::max(0, c - radius), c1 = std::min(cols - 1, c + radius);
  for (int rr = r0; rr <= r1; ++rr) {
    const float* row = g.data() + static_cast<std::size_t>(rr) * static_cast<std::size_t>(cols);
    for (int cc = c0; cc <= c1; ++cc) {
      const float v = row[cc];
      if (v > 0.0f) lo = std::min(lo, v);
    }
  }
  return lo;
}

// Relabels ground point i of `cell` as an obstacle point and moves it between the cell's counts.
void to_obstacle(std::size_t i, std::size_t cell, std::span<uint8_t> point_label, std::span<uint16_t> ground_points,
                 std::span<uint16_t> obstacle_points) noexcept {
  point_label[i] = kObstacle;
  if (ground_points[cell] > 0) --ground_points[cell];
  if (obstacle_points[cell] != std::numeric_limits<uint16_t>::max()) ++obstacle_points[cell];
}

}  // namespace

int reject_raised_ground(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const float> g,
                         int rows, int cols, const GroundModelParams& model, const GroundRefineParams& params,
                         std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                         std::span<uint16_t> cell_obstacle_points, std::span<float> floor, std::span<uint32_t> stamp,
                         uint32_t scan) noexcept {
  if (scan == 0) std::fill(stamp.begin(), stamp.end(), 0u);  // 0 never marks a valid entry
  const float max_rise_g = params.max_rise_m * 255.0f / model.height_limit_m;
  int relabelled = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (point_label[i] != kGround) continue;
    const auto cell = static_cast<std::size_t>(pixel_cell[i]);  // ground points always have a cell
    if (stamp[cell] != scan) {
      const int r = static_cast<int>(cell / static_cast<std::size_t>(cols));
      const int c = static_cast<int>(cell % static_cast<std::size_t>(cols));
      floor[cell] = window_floor(g, rows, cols, r, c, params.floor_radius_cells);
      stamp[cell] = scan;
    }
    if (g_from_height(points.z[i], model.height_limit_m) - floor[cell] <= max_rise_g) continue;
    to_obstacle(i, cell, point_label, cell_ground_points, cell_obstacle_points);
    ++relabelled;
  }
  return relabelled;
}

int split_obstacle_cells(const PointsView& points, std::span<const int32_t> pixel_cell,
                         std::span<const uint8_t> cell_state, std::span<const float> cell_min_z,
                         std::span<const float> cell_max_z, const GroundModelParams& model,
                         const GroundRefineParams& params, std::span<uint8_t> point_label,
                         std::span<uint16_t> cell_ground_points, std::span<uint16_t> cell_obstacle_points) noexcept {
  int relabelled = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (point_label[i] != kGround) continue;
    const auto cell = static_cast<std::size_t>(pixel_cell[i]);
    if (cell_state[cell] != static_cast<uint8_t>(CellState::kObstacle)) continue;
    if (cell_max_z[cell] - cell_min_z[cell] <= params.tall_spread_m) continue;  // a kerb, not a wall
    if (points.z[i] - cell_min_z[cell] < model.low_band_m) continue;
    to_obstacle(i, cell, point_label, cell_ground_points, cell_obstacle_points);
    ++relabelled;
  }
  return relabelled;
}

int label_beyond_map(const PointsView& points, std::span<const int32_t> pixel_cell, int rows, int cols,
                     const GroundModelParams& model, const GroundRefineParams& params,
                     std::span<uint8_t> point_label, std::span<ColumnGround> columns) noexcept {
  int ground = 0;
  const auto ucols = static_cast<std::size_t>(cols);
  std::fill(columns.begin(), columns.begin() + static_cast<std::ptrdiff_t>(ucols), ColumnGround{});
  // Row by row (the image's memory order), each column keeping the last two ground points met below.
  for (int r = 0; r < rows; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    for (std::size_t c = 0; c < ucols; ++c) {
      const std::size_t i = row0 + c;
      if (!(points.range_m[i] > 0.0f)) continue;
      const bool inside = pixel_cell[i] >= 0;
      if (inside && point_label[i] != kGround) continue;
      ColumnGround& g = columns[c];
      // std::hypot is several times slower and its care for overflow is not needed at these magnitudes.
      const float d = std::sqrt(points.x[i] * points.x[i] + points.y[i] * points.y[i]), z = points.z[i];
      if (!inside) {
        bool is_ground = false;
        if (g.seen >= 2 && d > g.d2 && g.d2 > g.d1) {
          const float slope =
              std::clamp((g.z2 - g.z1) / (g.d2 - g.d1), -params.max_beyond_slope, params.max_beyond_slope);
          const float run = d - g.d2;
          is_ground = std::fabs(z - (g.z2 + slope * run)) <= model.point_ground_m + params.beyond_grade * run;
        }
        point_label[i] = is_ground ? kGround : kObstacle;
        if (!is_ground) continue;
        ++ground;
      } else if (!(d > g.d2)) {
        continue;
      }
      g.d1 = g.d2, g.z1 = g.z2, g.d2 = d, g.z2 = z;
      ++g.seen;
    }
  }
  return ground;
}

}  // namespace drivable::pipeline
