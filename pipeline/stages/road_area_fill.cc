#include "pipeline/stages/road_area_fill.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace drivable::pipeline {
namespace {

// Widening of every bin on each side, radians: more than the error of fast_atan2 (below 0.0015 rad, polar.h), so a
// cell the table puts in bin b has its centre inside the widened sector.
constexpr double kBinSlackRad = 0.01;
// Cells added on every side of the box: the rounding of the table's distances and of the box's own arithmetic.
constexpr int kBoxSlackCells = 2;
constexpr double kMaxReachM = 1e6;

}  // namespace

CellBox reach_box(const GridShape& grid, std::span<const float> reach) noexcept {
  const CellBox whole = CellBox::whole(grid);
  if (reach.empty() || !(grid.cell_m > 0.0f)) return whole;
  const double w = 2.0 * std::numbers::pi / static_cast<double>(reach.size());
  const double half_angle = 0.5 * w + kBinSlackRad;
  // The widened sector of radius r lies in the triangle of the origin and the two points at r / cos(half_angle)
  // along its edges (their chord touches the arc at the middle), so the box of those points holds it.
  const double outer = 1.0 / std::cos(half_angle);
  const double cos_slack = std::cos(kBinSlackRad), sin_slack = std::sin(kBinSlackRad);
  const double cos_w = std::cos(w), sin_w = std::sin(w);
  double x_min = 0.0, x_max = 0.0, y_min = 0.0, y_max = 0.0;
  double ex = 1.0, ey = 0.0;  // direction of the start of bin b (a rotation per bin: error ~1e-13 over a turn)
  for (const float r : reach) {
    const double nx = ex * cos_w - ey * sin_w, ny = ex * sin_w + ey * cos_w;  // start of bin b + 1
    if (!(static_cast<double>(r) < kMaxReachM)) return whole;
    if (r > 0.0f) {
      const double s = static_cast<double>(r) * outer;
      // The edges widened by the slack: start rotated back, end rotated on.
      const double ax = (ex * cos_slack + ey * sin_slack) * s, ay = (ey * cos_slack - ex * sin_slack) * s;
      const double bx = (nx * cos_slack - ny * sin_slack) * s, by = (ny * cos_slack + nx * sin_slack) * s;
      x_min = std::min({x_min, ax, bx});
      x_max = std::max({x_max, ax, bx});
      y_min = std::min({y_min, ay, by});
      y_max = std::max({y_max, ay, by});
    }
    ex = nx;
    ey = ny;
  }
  // Rows along x, columns along y (GridShape); floor() of the cell a coordinate falls in, then the slack.
  const double cell = static_cast<double>(grid.cell_m);
  const auto lower = [&](double v, int origin, int size) noexcept {
    return std::clamp(static_cast<int>(std::floor(v / cell)) + origin - kBoxSlackCells, 0, size);
  };
  const auto upper = [&](double v, int origin, int size) noexcept {
    return std::clamp(static_cast<int>(std::floor(v / cell)) + origin + kBoxSlackCells + 1, 0, size);
  };
  return CellBox{lower(x_min, grid.vehicle_row, grid.rows), upper(x_max, grid.vehicle_row, grid.rows),
                 lower(y_min, grid.vehicle_col, grid.cols), upper(y_max, grid.vehicle_col, grid.cols)};
}

void fill_within_reach(const GridShape& grid, const PolarLut& lut, std::span<const float> reach,
                       std::span<uint8_t> area, std::span<const float> hole_near,
                       std::span<const float> hole_far) noexcept {
  const CellBox box = reach_box(grid, reach);
  uint8_t* out = area.data();
  const auto ucols = static_cast<std::size_t>(grid.cols);
  if (box.empty()) {
    std::memset(out, 0, area.size());
    return;
  }
  const auto row_begin = static_cast<std::size_t>(box.row0) * ucols, row_end = static_cast<std::size_t>(box.row1) * ucols;
  std::memset(out, 0, row_begin);
  std::memset(out + row_end, 0, area.size() - row_end);
  const float* distance = lut.distance_m.data();
  const uint16_t* bin = lut.bin.data();
  const float* within = reach.data();
  const auto c0 = static_cast<std::size_t>(box.col0), c1 = static_cast<std::size_t>(box.col1);
  const bool holes = hole_near.size() == reach.size() && hole_far.size() == reach.size();
  const float* near = hole_near.data();
  const float* far = hole_far.data();
  for (std::size_t row0 = row_begin; row0 < row_end; row0 += ucols) {
    std::memset(out + row0, 0, c0);
    if (holes) {
      for (std::size_t c = row0 + c0; c < row0 + c1; ++c) {
        const float d = distance[c];
        const std::size_t b = bin[c];
        out[c] = d <= within[b] && !(d > near[b] && d < far[b]) ? 1 : 0;
      }
    } else {
      for (std::size_t c = row0 + c0; c < row0 + c1; ++c) out[c] = distance[c] <= within[bin[c]] ? 1 : 0;
    }
    std::memset(out + row0 + c1, 0, ucols - c1);
  }
}

}  // namespace drivable::pipeline
