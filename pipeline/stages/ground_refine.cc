#include "pipeline/stages/ground_refine.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "pipeline/stages/back_pixel_runs.h"
#include "pipeline/stages/overhead.h"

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

#if defined(__SSE2__)
// window_floor for radius 2 around an interior cell (all 25 cells inside the grid): per row one four-float load and
// one single-float load, non-positive values read as +inf. Min is exact in any order, so the result equals
// window_floor's.
float window_floor5_sse2(const float* centre, std::size_t stride) noexcept {
  const __m128 zero = _mm_setzero_ps(), inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const auto known = [&](__m128 x) noexcept {
    const __m128 positive = _mm_cmpgt_ps(x, zero);
    return _mm_or_ps(_mm_and_ps(positive, x), _mm_andnot_ps(positive, inf));
  };
  __m128 lo = inf, last = inf;
  const float* p = centre - 2 * stride - 2;
  for (int k = 0; k < 5; ++k, p += stride) {
    lo = _mm_min_ps(lo, known(_mm_loadu_ps(p)));
    last = _mm_min_ps(last, known(_mm_load_ss(p + 4)));  // lanes 1-3 of the load are 0: +inf
  }
  lo = _mm_min_ps(lo, last);
  lo = _mm_min_ps(lo, _mm_shuffle_ps(lo, lo, _MM_SHUFFLE(1, 0, 3, 2)));
  lo = _mm_min_ps(lo, _mm_shuffle_ps(lo, lo, _MM_SHUFFLE(2, 3, 0, 1)));
  return _mm_cvtss_f32(lo);
}
#endif

// Row and column of a flat cell index without an integer division (a 64-bit division per cell was a quarter of
// reject_raised_ground): the double product is off by at most one row, which the remainder check corrects.
struct RowCol {
  int r, c;
};
RowCol row_col(std::size_t cell, int cols, double inv_cols) noexcept {
  const auto i = static_cast<int64_t>(cell);
  auto r = static_cast<int64_t>(static_cast<double>(i) * inv_cols);
  int64_t c = i - r * cols;
  if (c < 0) {
    --r;
    c += cols;
  } else if (c >= cols) {
    ++r;
    c -= cols;
  }
  return RowCol{static_cast<int>(r), static_cast<int>(c)};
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
  const double inv_cols = 1.0 / static_cast<double>(std::max(cols, 1));
  const int radius = params.floor_radius_cells;
  for (std::size_t i = 0; i < n; ++i) {
    if (point_label[i] != kGround) continue;
    const auto cell = static_cast<std::size_t>(pixel_cell[i]);  // ground points always have a cell
    if (stamp[cell] != scan) {
      const RowCol at = row_col(cell, cols, inv_cols);
#if defined(__SSE2__)
      const bool interior = radius == 2 && at.r >= 2 && at.r + 2 < rows && at.c >= 2 && at.c + 2 < cols;
      floor[cell] = interior ? window_floor5_sse2(g.data() + cell, static_cast<std::size_t>(cols))
                             : window_floor(g, rows, cols, at.r, at.c, radius);
#else
      floor[cell] = window_floor(g, rows, cols, at.r, at.c, radius);
#endif
      stamp[cell] = scan;
    }
    if (g_from_height(points.z[i], model.height_limit_m) - floor[cell] <= max_rise_g) continue;
    to_obstacle(i, cell, point_label, cell_ground_points, cell_obstacle_points);
    ++relabelled;
  }
  return relabelled;
}

namespace {

// The window floor of `cell`, stored in its cache entry.
[[gnu::noinline]] float refresh_floor(std::span<const float> g, int rows, int cols, int radius, double inv_cols,
                                      std::size_t cell, FloorEntry& e, uint32_t scan) noexcept {
  const RowCol at = row_col(cell, cols, inv_cols);
#if defined(__SSE2__)
  const bool interior = radius == 2 && at.r >= 2 && at.r + 2 < rows && at.c >= 2 && at.c + 2 < cols;
  const float floor = interior ? window_floor5_sse2(g.data() + cell, static_cast<std::size_t>(cols))
                               : window_floor(g, rows, cols, at.r, at.c, radius);
#else
  const float floor = window_floor(g, rows, cols, at.r, at.c, radius);
#endif
  e.floor = floor;
  e.stamp = scan;
  return floor;
}

// The window floor of `cell` from the cache, computed and stored when the entry is stale (or always when scan is 0).
[[gnu::always_inline]] inline float cached_floor(std::span<const float> g, int rows, int cols, int radius,
                                                 double inv_cols, std::size_t cell, std::span<FloorEntry> cache,
                                                 uint32_t scan) noexcept {
  FloorEntry& e = cache[cell];
  if (scan != 0 && e.stamp == scan) return e.floor;
  return refresh_floor(g, rows, cols, radius, inv_cols, cell, e, scan);
}

}  // namespace

int label_and_refine_points(const PointsView& points, std::span<const int32_t> pixel_cell, std::span<const float> g,
                            int rows, int cols, std::span<const uint8_t> cell_state,
                            std::span<const float> cell_min_z, std::span<const float> cell_max_z,
                            const GroundModelParams& model, const GroundRefineParams& params,
                            std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                            std::span<uint16_t> cell_obstacle_points, std::span<FloorEntry> floor_cache,
                            uint32_t scan) noexcept {
  std::fill(cell_ground_points.begin(), cell_ground_points.end(), uint16_t{0});
  std::fill(cell_obstacle_points.begin(), cell_obstacle_points.end(), uint16_t{0});
  return label_and_refine_points_cleared(points, pixel_cell, g, rows, cols, cell_state, cell_min_z, cell_max_z, model,
                                         params, point_label, cell_ground_points, cell_obstacle_points, floor_cache,
                                         scan);
}

int label_and_refine_points_cleared(const PointsView& points, std::span<const int32_t> pixel_cell,
                                    std::span<const float> g, int rows, int cols, std::span<const uint8_t> cell_state,
                                    std::span<const float> cell_min_z, std::span<const float> cell_max_z,
                                    const GroundModelParams& model, const GroundRefineParams& params,
                                    std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                                    std::span<uint16_t> cell_obstacle_points, std::span<FloorEntry> floor_cache,
                                    uint32_t scan) noexcept {
  const double inv_cols = 1.0 / static_cast<double>(std::max(cols, 1));
  const int radius = params.floor_radius_cells;
  const float h = model.height_limit_m;
  const float max_rise_g = params.max_rise_m * 255.0f / h;
  constexpr uint16_t kCountLimit = 32768;  // a cell with this many points may saturate the three-pass counts
  constexpr auto kObstacleCell = static_cast<uint8_t>(CellState::kObstacle);
  bool crowded = false;
  int ground = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t cell = pixel_cell[i];
    if (cell < 0) {
      point_label[i] = static_cast<uint8_t>(PointLabel::kNone);
      continue;
    }
    const auto c = static_cast<std::size_t>(cell);
    const float gv = g[c], z = points.z[i];
    // Eq. 4 (label_points), then reject_raised_ground, then split_obstacle_cells, with their comparisons.
    bool is_ground = gv > 0.0f && std::fabs(height_from_g(gv, h) - z) < model.point_ground_m;
    if (is_ground) {
      const float floor = cached_floor(g, rows, cols, radius, inv_cols, c, floor_cache, scan);
      is_ground = g_from_height(z, h) - floor <= max_rise_g;
    }
    if (is_ground && cell_state[c] == kObstacleCell && !(cell_max_z[c] - cell_min_z[c] <= params.tall_spread_m)) {
      is_ground = z - cell_min_z[c] < model.low_band_m;
    }
    uint16_t& count = is_ground ? cell_ground_points[c] : cell_obstacle_points[c];
    if (count < std::numeric_limits<uint16_t>::max()) ++count;
    crowded |= count >= kCountLimit;
    point_label[i] = is_ground ? kGround : kObstacle;
    ground += is_ground ? 1 : 0;
  }
  if (!crowded) return ground;
  // The three passes as the stage ran them before, for exact saturated counts; the floors are cached by now.
  label_points(points, pixel_cell, g, model, point_label, cell_ground_points, cell_obstacle_points);
  ground = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (point_label[i] != kGround) continue;
    const auto c = static_cast<std::size_t>(pixel_cell[i]);
    const float floor = cached_floor(g, rows, cols, radius, inv_cols, c, floor_cache, scan);
    if (g_from_height(points.z[i], h) - floor <= max_rise_g) {
      ++ground;
      continue;
    }
    to_obstacle(i, c, point_label, cell_ground_points, cell_obstacle_points);
  }
  return ground - split_obstacle_cells(points, pixel_cell, cell_state, cell_min_z, cell_max_z, model, params,
                                       point_label, cell_ground_points, cell_obstacle_points);
}

int label_refine_discount_cleared(const PointsView& points, std::span<const int32_t> pixel_cell,
                                  std::span<const float> g, int rows, int cols, std::span<const uint8_t> cell_state,
                                  std::span<const float> cell_min_z, std::span<const float> cell_max_z,
                                  const GroundModelParams& model, const GroundRefineParams& params, float clearance_m,
                                  std::span<uint8_t> point_label, std::span<uint16_t> cell_ground_points,
                                  std::span<uint16_t> cell_obstacle_points, std::span<FloorEntry> floor_cache,
                                  uint32_t scan) noexcept {
  const double inv_cols = 1.0 / static_cast<double>(std::max(cols, 1));
  const int radius = params.floor_radius_cells;
  const float h = model.height_limit_m;
  const float max_rise_g = params.max_rise_m * 255.0f / h;
  // A cell of 65535 points or more (where the two calls' counts may saturate) holds at least a third of them, more
  // than 2^14, as ground, as counted obstacles or as taken-out obstacles: then some count reaches 2^14 or the
  // taken-out total does. Counts are added per run of pixels in one cell, in 32 bits: a count reaches 2^14 here
  // exactly when one of the two calls' counts passes it, so the OR of the sums tells the same.
  constexpr int kCountBits = 14;
  constexpr auto kObstacleCell = static_cast<uint8_t>(CellState::kObstacle);
  unsigned counts_seen = 0;
  int ground = 0, taken = 0;
  const std::size_t n = pixel_cell.size();
  for (std::size_t i = 0; i < n;) {
    const std::size_t mapped = next_mapped_pixel(pixel_cell.data(), i, n);
    for (; i < mapped; ++i) point_label[i] = static_cast<uint8_t>(PointLabel::kNone);
    // A range-map row meets a cell in runs of neighbouring pixels (several per cell at short range): what depends on
    // the cell only (its model height, whether it is a tall obstacle cell, its window floor) is read once per run.
    while (i < n && pixel_cell[i] >= 0) {
      const int32_t cell = pixel_cell[i];
      const auto c = static_cast<std::size_t>(cell);
      const float gv = g[c];
      const bool positive = gv > 0.0f;
      const float model_z = height_from_g(gv, h);
      // split_obstacle_cells' cell test: a Max-Min obstacle cell taller than a kerb.
      const bool tall = cell_state[c] == kObstacleCell && !(cell_max_z[c] - cell_min_z[c] <= params.tall_spread_m);
      const float min_z = cell_min_z[c];
      float floor = 0.0f;
      bool have_floor = false;
      unsigned ground_run = 0, obstacle_run = 0;
      do {
        const float z = points.z[i];
        // label_and_refine_points_cleared's tests in its order, then discount_overhead_obstacles' for obstacle points.
        bool is_ground = positive && std::fabs(model_z - z) < model.point_ground_m;
        if (is_ground) {
          if (!have_floor) {
            floor = cached_floor(g, rows, cols, radius, inv_cols, c, floor_cache, scan);
            have_floor = true;
          }
          is_ground = g_from_height(z, h) - floor <= max_rise_g;
        }
        if (is_ground && tall) is_ground = z - min_z < model.low_band_m;
        point_label[i] = is_ground ? kGround : kObstacle;
        if (is_ground) {
          ++ground_run;
        } else if (positive && !(z - model_z <= clearance_m)) {
          ++taken;  // below the saturation limit counting a point and taking it out again is not counting it
        } else {
          ++obstacle_run;
        }
      } while (++i < n && pixel_cell[i] == cell);
      ground += static_cast<int>(ground_run);
      const unsigned ground_sum = cell_ground_points[c] + ground_run;
      const unsigned obstacle_sum = cell_obstacle_points[c] + obstacle_run;
      cell_ground_points[c] = static_cast<uint16_t>(ground_sum);
      cell_obstacle_points[c] = static_cast<uint16_t>(obstacle_sum);
      counts_seen |= ground_sum | obstacle_sum;
    }
  }
  if ((counts_seen >> kCountBits) == 0 && (taken >> kCountBits) == 0) return ground;
  std::fill(cell_ground_points.begin(), cell_ground_points.end(), uint16_t{0});
  std::fill(cell_obstacle_points.begin(), cell_obstacle_points.end(), uint16_t{0});
  ground = label_and_refine_points_cleared(points, pixel_cell, g, rows, cols, cell_state, cell_min_z, cell_max_z,
                                           model, params, point_label, cell_ground_points, cell_obstacle_points,
                                           floor_cache, scan);
  discount_overhead_obstacles(points, pixel_cell, g, model, clearance_m, point_label, cell_obstacle_points);
  return ground;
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
  // Only points outside the map get a label, each from the ground below it in its column: a column is walked up to
  // its last such point (a few hundred columns of a scan have one), and only those columns are walked.
  int last_row = -1;
  for (int r = 0; r < rows; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    const float* range = points.range_m.data() + row0;
    const int32_t* cell = pixel_cell.data() + row0;
    std::size_t c = 0;
#if defined(__SSE2__)
    // Four pixels per compare: most blocks hold no return outside the map.
    const __m128 zero = _mm_setzero_ps();
    const __m128i none = _mm_setzero_si128();
    for (; c + 4 <= ucols; c += 4) {
      const __m128 has_return = _mm_cmpgt_ps(_mm_loadu_ps(range + c), zero);
      const __m128i off_map = _mm_cmplt_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(cell + c)), none);
      auto bits = static_cast<unsigned>(_mm_movemask_ps(_mm_and_ps(has_return, _mm_castsi128_ps(off_map))));
      if (bits == 0) continue;
      last_row = r;
      for (; bits != 0; bits &= bits - 1) columns[c + static_cast<std::size_t>(std::countr_zero(bits))].last_outside = r;
    }
#endif
    for (; c < ucols; ++c) {
      if (range[c] > 0.0f && cell[c] < 0) columns[c].last_outside = r, last_row = r;
    }
  }
  std::size_t active = 0;
  for (std::size_t c = 0; c < ucols; ++c) {
    if (columns[c].last_outside >= 0) columns[active++].active = static_cast<int>(c);
  }
  // Row by row (the image's memory order) over those columns, each keeping the last two ground points met below;
  // a column's walk depends on its own pixels only, so the labels are those of walking every column.
  for (int r = 0; r <= last_row; ++r) {
    const std::size_t row0 = static_cast<std::size_t>(r) * ucols;
    for (std::size_t k = 0; k < active; ++k) {
      const auto c = static_cast<std::size_t>(columns[k].active);
      const std::size_t i = row0 + c;
      if (r > columns[c].last_outside || !(points.range_m[i] > 0.0f)) continue;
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
