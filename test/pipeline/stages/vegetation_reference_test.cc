// E20's mark_vegetation (pipeline/stages/vegetation.h) against its first, one-return-at-a-time form (session 5,
// commit f9ea287, kept here as the reference: the vector kernels and the per-stretch window must mark the same
// cells, bit for bit), on simulated rotations of the grass scenes as the ground stage sees them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "pipeline/stages/perception.h"
#include "pipeline/stages/vegetation.h"
#include "test/pipeline/stages/sim_scan_sequence.h"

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


// One stretch of a ring: returns pixel[0..n) in column order. Accumulates the vegetation returns' heights above
// the soil into the cell sums of `acc`.
struct RefCellSums {
  uint16_t* count;
  float* sum;
  int32_t* touched;
  std::size_t touched_count;
};

void reference_mark_runs(const PointsView& points, std::span<const int32_t> pixel_cell, const int32_t* pixel, int n,
               float sensor_height_m, const VegetationParams& params, VegetationScratch& scratch,
               RefCellSums& acc) noexcept {
  const float noise_scale = params.noise_jumps * params.range_noise_m;
  float* arc = scratch.arc_m.data();
  int32_t* stretch = scratch.stretch.data();
  const auto same_stretch = [stretch](int a, int b) noexcept { return stretch[a] == stretch[b]; };
  int32_t* jumps = scratch.jumps.data();
  uint8_t* rough = scratch.rough.data();
  // Arc length along the ring (the tangential part of each step: grass tufts throw the range of grazing
  // returns back and forth by tenths of a metre), with a break where the ring leaves the surface.
  float ax = 0.0f, ay = 0.0f, az = 0.0f, a_rho = 0.0f;
  for (int k = 0; k < n; ++k) {
    const auto b = static_cast<std::size_t>(pixel[k]);
    const float bx = points.x[b], by = points.y[b], bz = points.z[b];
    const float b_rho = std::sqrt(bx * bx + by * by);
    if (k == 0) {
      arc[k] = 0.0f;
      stretch[k] = 0;
    } else {
      const float along = std::abs(ax * by - ay * bx) / std::max(b_rho, 0.1f);
      const bool linked = along <= params.max_neighbour_gap_m && std::abs(b_rho - a_rho) <= params.max_radial_jump_m &&
                          std::abs(bz - az) <= params.max_step_m;
      stretch[k] = stretch[k - 1] + (linked ? 0 : 1);
      arc[k] = linked ? arc[k - 1] + along : 0.0f;
    }
    ax = bx, ay = by, az = bz, a_rho = b_rho;
  }
  jumps[0] = 0;
  for (int k = 0; k < n; ++k) {
    int jump = 0;
    if (k > 0 && k < n - 1 && same_stretch(k - 1, k + 1)) {
      const float z = points.z[static_cast<std::size_t>(pixel[k])];
      const float mid = 0.5f * (points.z[static_cast<std::size_t>(pixel[k - 1])] +
                                points.z[static_cast<std::size_t>(pixel[k + 1])]);
      // Range noise moves a steep return up and down: the threshold grows with the sine of its depression.
      // |z - mid| > max(jump_m, noise_jumps x range_noise_m x (h - z) / range), without the division.
      const float range = points.range_m[static_cast<std::size_t>(pixel[k])];
      const float noise = noise_scale * std::max(sensor_height_m - z, 0.0f);
      jump = std::abs(z - mid) * range > std::max(params.jump_m * range, noise) ? 1 : 0;
    }
    jumps[k + 1] = jumps[k] + jump;
  }
  // The window [lo, hi) of returns within half_window_m along the ring (arc grows with k: two pointers).
  for (int k = 0, lo = 0, hi = 0; k < n; ++k) {
    while (!same_stretch(lo, k) || arc[k] - arc[lo] > params.half_window_m) ++lo;
    while (hi < n && same_stretch(hi, k) && arc[hi] - arc[k] <= params.half_window_m) ++hi;
    rough[k] = jumps[hi] - jumps[lo] >= params.min_jumps ? 1 : 0;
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
      left_z = points.z[static_cast<std::size_t>(pixel[a - 1])];
      for (int j = a - 2; j >= 0 && same_stretch(j, a - 1) && arc[a - 1] - arc[j] <= params.soil_reach_m; --j)
        left_z = std::min(left_z, points.z[static_cast<std::size_t>(pixel[j])]);
    }
    if (has_right) {
      right_z = points.z[static_cast<std::size_t>(pixel[b + 1])];
      for (int j = b + 2; j < n && same_stretch(j, b + 1) && arc[j] - arc[b + 1] <= params.soil_reach_m; ++j)
        right_z = std::min(right_z, points.z[static_cast<std::size_t>(pixel[j])]);
    }
    for (int k = a; k <= b; ++k) {
      const auto i = static_cast<std::size_t>(pixel[k]);
      float soil = 0.0f;
      if (!soil_height(has_left, left_s, left_z, has_right, right_s, right_z, arc[k], params.max_edge_m,
                       params.max_run_m, soil)) {
        continue;
      }
      const float above = points.z[i] - soil;
      if (above < params.min_height_m) continue;
      const auto cell = static_cast<std::size_t>(pixel_cell[i]);
      if (acc.count[cell] == 0) acc.touched[acc.touched_count++] = static_cast<int32_t>(cell);
      if (acc.count[cell] < UINT16_MAX) ++acc.count[cell];
      acc.sum[cell] += above;
    }
    a = next;
  }
}

std::size_t reference_mark_vegetation(const PointsView& points, std::span<const int32_t> pixel_cell, int rows, int cols,
                            const GridShape& grid, float sensor_height_m, std::span<const uint16_t> cell_points,
                            const VegetationParams& params, VegetationScratch& scratch,
                            std::span<uint8_t> vegetation_cell) noexcept {
  scratch.marked_count = 0;
  if (rows <= 0 || cols <= 0 || scratch.pixel.size() < static_cast<std::size_t>(cols)) return 0;
  const float noise_scale = params.noise_jumps * params.range_noise_m;
  uint16_t* cell_count = scratch.cell_count.data();
  float* cell_sum = scratch.cell_height_sum.data();
  RefCellSums acc{cell_count, cell_sum, scratch.touched.data(), 0};
  int32_t* pixel = scratch.pixel.data();
  int32_t* jump_at = scratch.jump_at.data();
  for (int r = 0; r < rows; ++r) {
    // The ring's returns, and where z jumps against its two neighbours (without the tests of mark_runs: a cheap
    // bound). Only where min_jumps of those lie close together can a return be rough; the rest of the ring (most
    // of a street: road, walls) is left out.
    const auto row0 = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    int n = 0, jump_count = 0;
    float z1 = 0.0f, z2 = 0.0f;  // the last two returns' heights
    for (int c = 0; c < cols; ++c) {
      const std::size_t i = row0 + static_cast<std::size_t>(c);
      if (!(points.range_m[i] > 0.0f) || pixel_cell[i] < 0) continue;
      const float z = points.z[i];
      if (n >= 2) {
        const float range = points.range_m[static_cast<std::size_t>(pixel[n - 1])];
        const float noise = noise_scale * std::max(sensor_height_m - z1, 0.0f);
        if (std::abs(z1 - 0.5f * (z2 + z)) * range > std::max(params.jump_m * range, noise)) jump_at[jump_count++] = n - 1;
      }
      z2 = z1;
      z1 = z;
      pixel[n++] = static_cast<int32_t>(i);
    }
    if (jump_count < params.min_jumps) continue;
    // Groups of jumps each within kHotGap returns of the last, with at least min_jumps; each with kHotMargin returns
    // either side (the soil beyond a run, the window's spill), merged where they overlap.
    int seg0 = -1, seg1 = -1;
    for (int g = 0; g < jump_count;) {
      int h = g;
      while (h + 1 < jump_count && jump_at[h + 1] - jump_at[h] <= kHotGap) ++h;
      if (h - g + 1 >= params.min_jumps) {
        const int s0 = std::max(jump_at[g] - kHotMargin, 0), s1 = std::min(jump_at[h] + kHotMargin + 1, n);
        if (seg1 >= s0) {
          seg1 = s1;
        } else {
          if (seg0 >= 0) reference_mark_runs(points, pixel_cell, pixel + seg0, seg1 - seg0, sensor_height_m, params, scratch, acc);
          seg0 = s0;
          seg1 = s1;
        }
      }
      g = h + 1;
    }
    if (seg0 >= 0) reference_mark_runs(points, pixel_cell, pixel + seg0, seg1 - seg0, sensor_height_m, params, scratch, acc);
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


void expect_same_cells_as_the_reference(const std::string& scene, const std::string& model) {
  const test::SimScanSequence seq = test::render_scan_sequence(scene, model, 2);
  StageList stages = make_perception_stages(seq.config, seq.geometry);
  auto frame = std::make_unique<Frame>();
  frame->allocate(seq.config, seq.geometry.rows, seq.geometry.cols, 1);
  const GridShape grid = GridShape::from(seq.config.grid);
  VegetationScratch scratch(seq.geometry.cols, grid.cells());
  std::vector<uint8_t> want(grid.cells(), 0);
  std::size_t short_total = 0;
  for (std::size_t k = 0; k < seq.scans.size(); ++k) {
    seq.load(k, *frame);
    for (auto& stage : stages) {
      stage->process(*frame);
      if (stage->name() == "ground") break;
    }
    const auto& b = frame->perception;
    const std::size_t pixels = static_cast<std::size_t>(b.image_rows) * static_cast<std::size_t>(b.image_cols);
    std::fill(want.begin(), want.end(), uint8_t{0});
    const std::size_t want_short = reference_mark_vegetation(
        perception_points(*frame), std::span<const int32_t>(b.pixel_cell).first(pixels), b.image_rows, b.image_cols,
        grid, static_cast<float>(b.sensor_height_m), b.cell_points, VegetationParams{}, scratch, want);
    EXPECT_EQ(b.short_vegetation_cells, want_short) << scene << " " << model << " scan " << k;
    EXPECT_TRUE(std::equal(want.begin(), want.end(), b.vegetation_cell.begin())) << scene << " " << model << " scan " << k;
    short_total += want_short;
  }
  EXPECT_GT(short_total, 50u);  // the scene has short vegetation: a real result was compared
}

TEST(VegetationReference, HillDownVlp16MarksTheCellsOfTheReference) {
  expect_same_cells_as_the_reference("hill-down", "vlp16");
}

TEST(VegetationReference, GrassEdgesHdl64MarksTheCellsOfTheReference) {
  expect_same_cells_as_the_reference("grass-edges", "hdl64e-s2");
}

}  // namespace
}  // namespace drivable::pipeline
