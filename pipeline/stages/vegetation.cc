#include "pipeline/stages/vegetation.h"

#include <algorithm>
#include <cmath>

#include "pipeline/stages/vegetation_ring.h"

namespace drivable::pipeline {

namespace {

constexpr uint8_t kCandidate = 3;  // vegetation_cell while the cells are classified
constexpr int kSmoothEnd = 3;      // returns without a jump that make the end of a run
// mark_vegetation's cheap bound: jumps more than kHotGap returns apart are not in one window (0.5 m either side at
// >= 0.8 cm between returns: a ring 2.3 m out at 0.2 degrees), and a run's soil lies within kHotMargin returns.
constexpr int kHotGap = 128;
constexpr int kHotMargin = 256;

// The soil height at arc `s` from the ends of a rough run (either may be missing: has_* false): interpolated when
// both ends are known and at most max_run_m apart, else the end within max_edge_m; false when there is none.
bool soil_height(bool has_left, float left_s, float left_z, bool has_right, float right_s, float right_z, float s,
                 float max_edge_m, float max_run_m, float& z) noexcept {
  if (has_left && has_right && right_s - left_s <= max_run_m) {
    const float span = right_s - left_s;
    const float u = span > 0.0f ? (s - left_s) / span : 0.5f;
    z = left_z + u * (right_z - left_z);
    return true;
  }
  const bool left = has_left && s - left_s <= max_edge_m;
  const bool right = has_right && right_s - s <= max_edge_m;
  if (left) z = left_z;
  if (right) z = right_z;
  return left || right;
}

}  // namespace

VegetationScratch::VegetationScratch(int cols, std::size_t cells) {
  const auto n = static_cast<std::size_t>(std::max(cols, 0));
  cell_count.assign(cells, 0);
  cell_height_sum.assign(cells, 0.0f);
  touched.assign(cells, 0);
  marked.assign(cells, 0);
  kind.assign(cells, 0);
  pixel.assign(n, 0);
  arc_m.assign(n, 0.0f);
  stretch.assign(n, 0);
  jumps.assign(n + 1, 0);
  jump_at.assign(n, 0);
  rough.assign(n, 0);
  ring_z.assign(n, 0.0f);
  ring_range.assign(n, 0.0f);
  ring_x.assign(n, 0.0f);
  ring_y.assign(n, 0.0f);
  rho.assign(n, 0.0f);
  along.assign(n, 0.0f);
  linked.assign(n, 0);
}

// One stretch of a ring: returns 0..n) of the ring's compacted returns (pixel, z; their jumps by find_jumps: the
// indices in [jump, jump_end), relative to the stretch's first return). Accumulates the vegetation returns'
// heights above the soil into the cell sums of `acc`.
struct CellSums {
  uint16_t* count;
  float* sum;
  int32_t* touched;
  std::size_t touched_count;
};

struct Stretch {
  const int32_t* pixel;
  const float* z;
  int n;
  const int32_t* jump;  // the ring's jumps in this stretch, increasing, as ring indices
  const int32_t* jump_end;
  int first;            // ring index of return 0
};

void mark_runs(const PointsView& points, std::span<const int32_t> pixel_cell, const Stretch& s,
               const VegetationParams& params, VegetationScratch& scratch, CellSums& acc) noexcept {
  const int32_t* pixel = s.pixel;
  const float* zs = s.z;
  const int n = s.n;
  float* arc = scratch.arc_m.data();
  int32_t* stretch = scratch.stretch.data();
  const auto same_stretch = [stretch](int a, int b) noexcept { return stretch[a] == stretch[b]; };
  int32_t* jumps = scratch.jumps.data();
  uint8_t* rough = scratch.rough.data();
  // Arc length along the ring (the tangential part of each step: grass tufts throw the range of grazing
  // returns back and forth by tenths of a metre), with a break where the ring leaves the surface.
  float* xs = scratch.ring_x.data();
  float* ys = scratch.ring_y.data();
  for (int k = 0; k < n; ++k) {
    const auto b = static_cast<std::size_t>(pixel[k]);
    xs[k] = points.x[b];
    ys[k] = points.y[b];
  }
  const float* along = scratch.along.data();
  const uint8_t* linked = scratch.linked.data();
  ring_links(xs, ys, zs, n, {params.max_neighbour_gap_m, params.max_radial_jump_m, params.max_step_m},
             scratch.rho.data(), scratch.along.data(), scratch.linked.data());
  if (n > 0) {
    arc[0] = 0.0f;
    stretch[0] = 0;
  }
  for (int k = 1; k < n; ++k) {
    stretch[k] = stretch[k - 1] + (linked[k] != 0 ? 0 : 1);
    arc[k] = linked[k] != 0 ? arc[k - 1] + along[k] : 0.0f;
  }
  // The jumps of find_jumps, less those whose neighbours are not both in the return's stretch (jumps[k]: how many
  // before return k).
  {
    int count = 0, filled = 0;  // jumps[0..filled] hold count
    jumps[0] = 0;
    for (const int32_t* j = s.jump; j != s.jump_end; ++j) {
      const int k = *j - s.first;
      if (k <= 0 || k >= n - 1 || !same_stretch(k - 1, k + 1)) continue;
      std::fill(jumps + filled + 1, jumps + k + 1, count);
      filled = k;
      ++count;
    }
    std::fill(jumps + filled + 1, jumps + n + 1, count);
  }
  // The window [lo, hi) of returns within half_window_m along the ring, per stretch (arc grows with k there: two
  // pointers); a stretch with fewer than min_jumps jumps has no rough return.
  for (int s0 = 0; s0 < n;) {
    int s1 = s0 + 1;
    while (s1 < n && stretch[s1] == stretch[s0]) ++s1;
    if (jumps[s1] - jumps[s0] < params.min_jumps) {
      std::fill(rough + s0, rough + s1, uint8_t{0});
    } else {
      for (int k = s0, lo = s0, hi = s0; k < s1; ++k) {
        while (arc[k] - arc[lo] > params.half_window_m) ++lo;
        while (hi < s1 && arc[hi] - arc[k] <= params.half_window_m) ++hi;
        const int j = jumps[hi] - jumps[lo];
        rough[k] = j >= params.min_jumps && static_cast<float>(j) >= params.min_jump_share * static_cast<float>(hi - lo) ? 1 : 0;
      }
    }
    s0 = s1;
  }
  // Runs of rough returns, against the soil at their ends.
  for (int a = 0; a < n;) {
    if (!rough[a]) {
      ++a;
      continue;
    }
    // The run goes on over smooth stretches shorter than merge_gap_m (flat tops between tufts), so that its ends
    // are on the surface beside the vegetation.
    int b = a;
    for (int j = a + 1; j < n && same_stretch(b, j) && arc[j] - arc[b] <= params.merge_gap_m; ++j) {
      if (rough[j]) b = j;
    }
    const int next = b + 1;
    // The window spills half a metre past the vegetation: the run is from its first jump to its last.
    while (a < b && jumps[a + 1] == jumps[a]) ++a;
    while (b > a && jumps[b + 1] == jumps[b]) --b;
    // An end is the surface beside the vegetation only where that is smooth for a few returns (not the first
    // return of a stretch that starts inside the vegetation).
    const int e = kSmoothEnd;
    const bool has_left = a >= e && same_stretch(a - e, a) && jumps[a] == jumps[a - e];
    const bool has_right = b + e < n && same_stretch(b, b + e) && jumps[b + e + 1] == jumps[b + 1];
    const float left_s = has_left ? arc[a - 1] : 0.0f, right_s = has_right ? arc[b + 1] : 0.0f;
    // The soil there is the lowest return of the smooth surface within soil_reach_m beyond the end: the ring
    // climbs the face of a grass strip smoothly before its first jump.
    float left_z = 0.0f, right_z = 0.0f;
    if (has_left) {
      left_z = zs[a - 1];
      for (int j = a - 2; j >= 0 && same_stretch(j, a - 1) && arc[a - 1] - arc[j] <= params.soil_reach_m; --j)
        left_z = std::min(left_z, zs[j]);
    }
    if (has_right) {
      right_z = zs[b + 1];
      for (int j = b + 2; j < n && same_stretch(j, b + 1) && arc[j] - arc[b + 1] <= params.soil_reach_m; ++j)
        right_z = std::min(right_z, zs[j]);
    }
    for (int k = a; k <= b; ++k) {
      float soil = 0.0f;
      if (!soil_height(has_left, left_s, left_z, has_right, right_s, right_z, arc[k], params.max_edge_m,
                       params.max_run_m, soil)) {
        continue;
      }
      const float above = zs[k] - soil;
      if (above < params.min_height_m) continue;
      const auto cell = static_cast<std::size_t>(pixel_cell[static_cast<std::size_t>(pixel[k])]);
      if (acc.count[cell] == 0) acc.touched[acc.touched_count++] = static_cast<int32_t>(cell);
      if (acc.count[cell] < UINT16_MAX) ++acc.count[cell];
      acc.sum[cell] += above;
    }
    a = next;
  }
}

std::size_t mark_vegetation(const PointsView& points, std::span<const int32_t> pixel_cell, int rows, int cols,
                            const GridShape& grid, float sensor_height_m, std::span<const uint16_t> cell_points,
                            const VegetationParams& params, VegetationScratch& scratch,
                            std::span<uint8_t> vegetation_cell) noexcept {
  scratch.marked_count = 0;
  if (rows <= 0 || cols <= 0 || scratch.pixel.size() < static_cast<std::size_t>(cols)) return 0;
  const JumpTest test{params.jump_m, params.noise_jumps * params.range_noise_m, sensor_height_m};
  uint16_t* cell_count = scratch.cell_count.data();
  float* cell_sum = scratch.cell_height_sum.data();
  CellSums acc{cell_count, cell_sum, scratch.touched.data(), 0};
  int32_t* pixel = scratch.pixel.data();
  float* ring_z = scratch.ring_z.data();
  int32_t* jump_at = scratch.jump_at.data();
  for (int r = 0; r < rows; ++r) {
    // The ring's returns, and where z jumps against its two neighbours (without the tests of mark_runs: a cheap
    // bound). Only where min_jumps of those lie close together can a return be rough; the rest of the ring (most
    // of a street: road, walls) is left out.
    const auto row0 = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    const int n = gather_ring(points.range_m.data() + row0, points.z.data() + row0, pixel_cell.data() + row0, cols,
                              static_cast<int32_t>(row0), pixel, ring_z, scratch.ring_range.data());
    const int jump_count = find_jumps(ring_z, scratch.ring_range.data(), n, test, jump_at);
    if (jump_count == 0 || jump_count < params.min_jumps) continue;
    // Groups of jumps each within kHotGap returns of the last, with at least min_jumps; each with kHotMargin returns
    // either side (the soil beyond a run, the window's spill), merged where they overlap.
    int seg0 = -1, seg1 = -1;
    const auto run_segment = [&]() noexcept {
      const int32_t* end = jump_at + jump_count;
      const int32_t* first = std::lower_bound(static_cast<const int32_t*>(jump_at), end, seg0);
      const int32_t* last = std::lower_bound(first, end, seg1);
      mark_runs(points, pixel_cell, {pixel + seg0, ring_z + seg0, seg1 - seg0, first, last, seg0}, params, scratch,
                acc);
    };
    for (int g = 0; g < jump_count;) {
      int h = g;
      while (h + 1 < jump_count && jump_at[h + 1] - jump_at[h] <= kHotGap) ++h;
      if (h - g + 1 >= params.min_jumps) {
        const int s0 = std::max(jump_at[g] - kHotMargin, 0), s1 = std::min(jump_at[h] + kHotMargin + 1, n);
        if (seg1 >= s0) {
          seg1 = s1;
        } else {
          if (seg0 >= 0) run_segment();
          seg0 = s0;
          seg1 = s1;
        }
      }
      g = h + 1;
    }
    if (seg0 >= 0) run_segment();
  }
  const std::size_t touched = acc.touched_count;
  // Cells most of whose returns are vegetation; then of those the short ones: a vehicle drives over a patch of
  // vegetation, not a tuft, so the height that counts is the mean over the vegetation cells around (5 x 5 cells).
  std::size_t candidates = 0;
  for (std::size_t k = 0; k < touched; ++k) {
    const auto cell = static_cast<std::size_t>(scratch.touched[k]);
    if (2 * static_cast<int>(cell_count[cell]) > static_cast<int>(cell_points[cell])) {
      vegetation_cell[cell] = kCandidate;  // any non-zero value: the patch loop below reads "vegetation or not"
      scratch.touched[candidates++] = static_cast<int32_t>(cell);
    } else {
      cell_count[cell] = 0;
      cell_sum[cell] = 0.0f;
    }
  }
  std::size_t short_cells = 0;
  const int grid_cols = grid.cols;
  for (std::size_t k = 0; k < candidates; ++k) {
    const int cell = scratch.touched[k];
    const int r = cell / grid_cols, c = cell % grid_cols;
    float sum = 0.0f;
    int cells = 0;
    const int pr = params.patch_radius_cells;
    for (int rr = std::max(r - pr, 0); rr <= std::min(r + pr, grid.rows - 1); ++rr) {
      for (int cc = std::max(c - pr, 0); cc <= std::min(c + pr, grid_cols - 1); ++cc) {
        const auto j = static_cast<std::size_t>(grid.index(rr, cc));
        if (vegetation_cell[j] == 0) continue;
        sum += cell_sum[j] / static_cast<float>(cell_count[j]);
        ++cells;
      }
    }
    const bool is_short = cells >= params.min_patch_cells && sum <= params.max_height_m * static_cast<float>(cells);
    scratch.kind[k] = is_short ? kShortVegetation : kTallVegetation;
    short_cells += is_short ? 1 : 0;
  }
  for (std::size_t k = 0; k < candidates; ++k) {
    const auto cell = static_cast<std::size_t>(scratch.touched[k]);
    vegetation_cell[cell] = scratch.kind[k];
    scratch.marked[k] = static_cast<int32_t>(cell);
    cell_count[cell] = 0;
    cell_sum[cell] = 0.0f;
  }
  scratch.marked_count = candidates;
  return short_cells;
}

int drop_vegetation_edges(std::span<const float> g, std::span<const float> cell_max_z,
                          std::span<const uint8_t> vegetation_cell, std::span<const int32_t> cells,
                          const GridShape& grid, float verge_rise_m, std::span<uint8_t> step_cell,
                          std::span<uint8_t> obstacle_cell) noexcept {
  int cleared = 0;
  for (const int32_t v : cells) {
    const auto vi = static_cast<std::size_t>(v);
    if (vegetation_cell[vi] != kShortVegetation) continue;
    const int r = v / grid.cols, c = v % grid.cols;
    for (int rr = std::max(r - 2, 0); rr <= std::min(r + 2, grid.rows - 1); ++rr) {
      for (int cc = std::max(c - 2, 0); cc <= std::min(c + 2, grid.cols - 1); ++cc) {
        const auto j = static_cast<std::size_t>(grid.index(rr, cc));
        if (step_cell[j] && (j == vi || g[j] < g[vi])) {
          step_cell[j] = 0;
          ++cleared;
        }
        if (obstacle_cell[j] && cell_max_z[j] <= cell_max_z[vi] + verge_rise_m) {
          obstacle_cell[j] = 0;
          ++cleared;
        }
      }
    }
  }
  return cleared;
}

}  // namespace drivable::pipeline
