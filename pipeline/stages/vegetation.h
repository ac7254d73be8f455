// Extension E20 (docs/perception.md): short vegetation, which the vehicle drives over. Along a ring (a range-map
// row) the returns of grass jump from sample to sample by centimetres (blades and tufts), where a road, a sidewalk
// or a kerb top varies by the range noise (millimetres at the grazing angles of ground returns) and a kerb crossed
// by the ring makes two or three jumps. So a return is rough when several second differences of z along its ring
// within half a metre exceed 1.5 cm; a run of rough returns is vegetation, standing above the soil seen at the
// run's ends (interpolated along the ring). A cell is short vegetation when most of its returns are vegetation and
// their mean height above the soil is at most max_height_m; its cells then neither step (E1) nor stop the road-area
// walk. Taller vegetation stays what the ground model makes of it.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/perception_buffers.h"

namespace drivable::pipeline {

struct VegetationParams {
  float jump_m = 0.015f;             // |z - mean z of the two ring neighbours| that counts as a jump, at least, and
  float range_noise_m = 0.01f;       // at least noise_jumps times the height noise that this range noise (1 sigma)
  float noise_jumps = 3.0f;          // makes in a second difference of a return seen that steeply
  float half_window_m = 0.5f;        // the returns within this (along the ring) each side of a return are looked at
  int min_jumps = 5;                 // of them at least this many jump (a kerb the ring crosses makes two or three)
  float min_jump_share = 0.05f;      // and at least this share of them: 1.3 m out a ring has ~200 returns per metre, and
                                     // range noise alone makes five jumps among them (false grass on a concrete floor)
  float max_neighbour_gap_m = 0.3f;  // ring neighbours farther apart along the ring are not neighbours,
  float max_radial_jump_m = 3.0f;    // nor those this much apart in horizontal range (a pole before the field),
  float max_step_m = 0.5f;           // nor those this much apart in height
  float merge_gap_m = 1.0f;          // rough runs this close along the ring are one run
  float soil_reach_m = 1.5f;         // the soil at a run's end: the lowest return this far beyond it
  float max_edge_m = 6.0f;           // a run with one end only: the soil there holds this far along the ring
  float max_run_m = 30.0f;           // a run with both ends: interpolated up to this long
  float max_height_m = 0.2f;         // short: the mean top at most this above the soil (what the vehicle drives over)
  int patch_radius_cells = 2;        // a cell's patch: the cells this close in rows and columns
  int min_patch_cells = 6;           // of them at least this many vegetation cells
  float verge_rise_m = 0.05f;        // a strip's face: an obstacle cell at most this above the vegetation's top
  float min_height_m = -0.05f;       // a return below the soil is not vegetation (a pothole's floor)
};

// Scratch of mark_vegetation, sized once for an image `cols` wide over a grid of `cells`.
struct VegetationScratch {
  // One ring at a time.
  std::vector<int32_t> pixel;    // the ring's returns in the map, in column order
  std::vector<float> arc_m;      // distance along the ring from the start of the return's stretch
  std::vector<int32_t> stretch;  // stretches of the ring without a gap, numbered in column order
  std::vector<int32_t> jumps;    // prefix sums of the jumps
  std::vector<int32_t> jump_at;  // the returns where z jumps (the cheap bound)
  std::vector<uint8_t> rough;
  std::vector<float> ring_z, ring_range;  // z and range of the ring's returns (as pixel)
  std::vector<float> ring_x, ring_y;      // x, y of a hot stretch's returns, and the links between them
  std::vector<float> rho, along;          // (vegetation_ring.h ring_links)
  std::vector<uint8_t> linked;
  // Per cell, 0 between calls: vegetation returns and the sum of their heights above the soil.
  std::vector<uint16_t> cell_count;
  std::vector<float> cell_height_sum;
  std::vector<int32_t> touched;  // cells with cell_count > 0
  std::size_t touched_count = 0;
  std::vector<uint8_t> kind;     // class of each vegetation cell while they are classified
  std::vector<int32_t> marked;   // cells vegetation_cell has set, this call
  std::size_t marked_count = 0;
  [[nodiscard]] std::span<const int32_t> cells() const noexcept { return {marked.data(), marked_count}; }
  VegetationScratch(int cols, std::size_t cells);
};

// Values of vegetation_cell (0 = not vegetation).
inline constexpr uint8_t kShortVegetation = 1;
inline constexpr uint8_t kTallVegetation = 2;

// vegetation_cell[c] = kShortVegetation / kTallVegetation for the cells most of whose returns are vegetation, by the
// mean height of their patch (vegetation_cell must be 0 elsewhere on entry: the caller clears the cells it set
// before, which lie among the cells with returns). Returns outside the map (pixel_cell < 0) take no part. The cells
// set are listed in scratch.cells(). Returns the short-vegetation cells.
std::size_t mark_vegetation(const PointsView& points, std::span<const int32_t> pixel_cell, int rows, int cols,
                            const GridShape& grid, float sensor_height_m, std::span<const uint16_t> cell_points, const VegetationParams& params,
                            VegetationScratch& scratch, std::span<uint8_t> vegetation_cell) noexcept;

// Clears the marks that short vegetation makes around the cells in `cells` (the vegetation cells: VegetationScratch
// ::marked) that are short: the steps (E1) on them and on the cells within two cells whose model height G is below
// theirs (the soil beside a grass strip: E1 marks both cells of a step pair, and pairs reach two cells), and the
// obstacle cells within two cells that reach at most verge_rise_m above their top (the face of the strip, which
// Max-Min makes an obstacle cell where a ring climbs it). Returns the marks cleared.
int drop_vegetation_edges(std::span<const float> g, std::span<const float> cell_max_z,
                          std::span<const uint8_t> vegetation_cell, std::span<const int32_t> cells,
                          const GridShape& grid, float verge_rise_m, std::span<uint8_t> step_cell,
                          std::span<uint8_t> obstacle_cell) noexcept;

}  // namespace drivable::pipeline
