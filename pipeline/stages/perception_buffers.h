// Outputs of the perception stages that travel with a frame (owned by pipeline/stages).
//
// Every buffer is sized once by allocate() from the grid geometry and the range-image size and then only
// overwritten. Per-pixel buffers cover layer 0 of the range image (index = row * cols + col); per-cell buffers
// cover the elevation map (index = row * cols + col, row along x forward, column along y left), which has the
// geometry of config::GridConfig and of the OutputGrid that leaves the daemon.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "config/config.h"

namespace drivable::pipeline {

// Geometry of a square-cell grid centred on the vehicle. Cell (r, c) covers x in [(r - vehicle_row) * cell_m,
// +cell_m) and y in [(c - vehicle_col) * cell_m, +cell_m), metres in the vehicle frame (paper Eq. 2).
struct GridShape {
  int rows = 0, cols = 0;
  float cell_m = 0.2f;
  int vehicle_row = 0, vehicle_col = 0;

  [[nodiscard]] std::size_t cells() const noexcept {
    return static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  }
  [[nodiscard]] int index(int r, int c) const noexcept { return r * cols + c; }
  [[nodiscard]] bool contains(int r, int c) const noexcept { return r >= 0 && r < rows && c >= 0 && c < cols; }
  // Cell index of a point, or -1 outside the grid.
  [[nodiscard]] int cell_of(float x, float y) const noexcept {
    const float fr = std::floor(x / cell_m), fc = std::floor(y / cell_m);
    // NaN and values past int's range lie outside every grid (and their cast to int would be undefined).
    if (!(std::fabs(fr) < 1e9f) || !(std::fabs(fc) < 1e9f)) return -1;
    const int r = static_cast<int>(fr) + vehicle_row;
    const int c = static_cast<int>(fc) + vehicle_col;
    return contains(r, c) ? index(r, c) : -1;
  }
  // Centre of cell (r, c), metres, vehicle frame.
  [[nodiscard]] float centre_x(int r) const noexcept { return (static_cast<float>(r - vehicle_row) + 0.5f) * cell_m; }
  [[nodiscard]] float centre_y(int c) const noexcept { return (static_cast<float>(c - vehicle_col) + 0.5f) * cell_m; }
  // The grid at half resolution (paper Section 3.1: 250 x 375 for 500 x 750).
  [[nodiscard]] GridShape half() const noexcept {
    return GridShape{(rows + 1) / 2, (cols + 1) / 2, cell_m * 2.0f, vehicle_row / 2, vehicle_col / 2};
  }
  static GridShape from(const config::GridConfig& g) noexcept {
    return GridShape{g.rows, g.cols, static_cast<float>(g.cell_m), g.vehicle_row, g.vehicle_col};
  }
};

// A rectangle of cells of a GridShape: rows [row0, row1), columns [col0, col1); empty when either range is.
struct CellBox {
  int row0 = 0, row1 = 0, col0 = 0, col1 = 0;

  [[nodiscard]] bool empty() const noexcept { return row0 >= row1 || col0 >= col1; }
  [[nodiscard]] static CellBox whole(const GridShape& g) noexcept { return CellBox{0, g.rows, 0, g.cols}; }
  // This box grown by `cells` on every side, clipped to `g`.
  [[nodiscard]] CellBox grown(int cells, const GridShape& g) const noexcept {
    if (empty()) return *this;
    return CellBox{row0 - cells < 0 ? 0 : row0 - cells, row1 + cells > g.rows ? g.rows : row1 + cells,
                   col0 - cells < 0 ? 0 : col0 - cells, col1 + cells > g.cols ? g.cols : col1 + cells};
  }
};

// Sets every cell of `box` that is not in `keep` to `value` (the cells a pass over `keep` does not overwrite).
template <typename T>
void fill_box_except(std::span<T> v, const GridShape& grid, const CellBox& box, const CellBox& keep, T value) noexcept {
  if (box.empty()) return;
  const auto fill = [&](int r, int c0, int c1) noexcept {
    T* row = v.data() + static_cast<std::size_t>(grid.index(r, 0));
    for (int c = c0; c < c1; ++c) row[c] = value;
  };
  for (int r = box.row0; r < box.row1; ++r) {
    if (keep.empty() || r < keep.row0 || r >= keep.row1) {
      fill(r, box.col0, box.col1);
      continue;
    }
    fill(r, box.col0, std::min(box.col1, keep.col0));
    fill(r, std::max(box.col0, keep.col1), box.col1);
  }
}

// Max-Min elevation-map classes of a cell (paper Section 2.1).
enum class CellState : uint8_t { kUnknown = 0, kGround = 1, kObstacle = 2 };
// Per-point labels of the ground segmentation (paper Eq. 4); kNone = no return or outside the grid.
enum class PointLabel : uint8_t { kNone = 0, kGround = 1, kObstacle = 2 };

// Sensor height and tilt over the ground, as estimated from the scan (pipeline/stages/mount_estimator.h).
struct MountEstimate {
  bool valid = false;          // false: too few ground candidates in this scan
  double height_m = 0.0;       // sensor origin above the fitted ground plane, metres
  double roll_deg = 0.0;       // rotation sensor -> level frame (config::Pose convention, roll then pitch)
  double pitch_deg = 0.0;
  double rms_m = 0.0;          // RMS distance of the inliers to the plane, metres
  int inliers = 0;
  // Only when a mounting pose is configured: the ground seen in the vehicle frame is not at z = 0 / not level
  // beyond the tolerances of docs/perception.md, for several scans in a row (a knocked or mis-configured sensor).
  bool disagrees = false;
  uint64_t disagreeing_scans = 0;  // running count of scans that disagreed
};

struct PerceptionBuffers {
  GridShape grid;       // elevation map = output grid geometry
  GridShape half_grid;  // reachable-area search resolution
  int image_rows = 0, image_cols = 0;

  // Points of layer 0 in the level ground frame when the scan came in the sensor frame (the mount stage fills
  // them from its estimate); unused when the scan is already in the vehicle frame. Metres.
  bool use_levelled = false;
  std::vector<float> level_x, level_y, level_z;
  // Layer 0 as the sensor delivered it (each return in the vehicle frame of its own firing time) when the deskew
  // stage moved the scan (deskew.h): smooth across the whole rotation, for the range-map smoothness of Eq. 9, where
  // the moved scan jumps at the seam by the motion of one rotation. Metres.
  bool deskewed = false;
  std::vector<float> skewed_x, skewed_y, skewed_z;
  double sensor_height_m = 0.0;  // mounting height the stages use this scan (configured or estimated), metres
  double sensor_tilt_deg = 0.0;  // tilt of the sensor axis from vertical (configured or estimated), degrees
  MountEstimate mount;

  // Per pixel (layer 0).
  std::vector<int32_t> pixel_cell;   // elevation-map cell of the point, -1 = no return / outside
  std::vector<uint8_t> point_label;  // PointLabel
  std::vector<uint8_t> road_pixel;   // 1 = road point (Eq. 8, Eq. 9, large component)

  // Per cell, full resolution.
  std::vector<float> cell_min_z, cell_max_z;  // metres; +inf / -inf where empty
  std::vector<uint16_t> cell_points;          // returns in the cell (saturating)
  std::vector<uint8_t> cell_state;            // CellState (Max-Min)
  // cell_min_z, cell_max_z, cell_points and cell_state are empty (+inf, -inf, 0, kUnknown) outside cell_box, and
  // cell_ground_points, cell_obstacle_points and obstacle_cell are 0 outside count_box (when known; else nothing is
  // known): the elevation and ground stages clear only those boxes. A fresh allocate() leaves every cell empty,
  // which any box describes.
  bool cell_box_known = false;
  CellBox cell_box;
  bool count_box_known = false;
  CellBox count_box;
  std::vector<float> overhead_scratch;        // drop_overhead_cells (overhead.h)
  std::vector<float> ground_g;                // ground model G after dilation and filter, Eq. 5 units, 0 = unknown
  // ground_g and step_cell are 0 outside ground_box (when ground_box_known; else nothing is known): the ground stage
  // clears and recomputes only that box. A fresh allocate() leaves both all 0, which any box describes.
  bool ground_box_known = false;
  CellBox ground_box;
  // The frame's OutputGrid::height_m is NaN outside grid_height_box (when known): the grid stage writes only that box.
  bool grid_height_box_known = false;
  CellBox grid_height_box;
  // previous_moved, drivable and drivable_probability are 0 outside fused_box (when known): the fusion stage clears
  // and decides only there.
  bool fused_box_known = false;
  CellBox fused_box;
  // The frame's OutputGrid::cls is kUnknown and its confidence 0 outside output_box (when known): the grid stage
  // writes only that box.
  bool output_box_known = false;
  CellBox output_box;
  std::vector<uint16_t> cell_ground_points;   // points labelled ground by Eq. 4 (saturating)
  std::vector<uint16_t> cell_obstacle_points; // points labelled obstacle by Eq. 4 (saturating)
  std::vector<uint8_t> obstacle_cell;         // 1 = obstacle for reachability and output (docs/perception.md)
  std::vector<uint8_t> step_cell;             // 1 = ground model steps to a neighbour cell (kerb), not drivable
  std::vector<uint8_t> vegetation_cell;       // kShortVegetation / kTallVegetation / 0 (E20, vegetation.h); 0 outside count_box
  std::size_t short_vegetation_cells = 0;     // of them short
  std::vector<uint8_t> road_area;             // M2
  std::vector<uint8_t> reach_mask;            // search mask of Section 3.1 step 1 (upsampled)
  std::vector<uint8_t> reachable;             // M3
  std::vector<uint8_t> previous_moved;        // M1: last drivable area moved by the ego motion
  std::vector<uint8_t> drivable;              // A_d
  std::vector<float> drivable_probability;    // p1 / (p1 + p2) of Eq. 24 (Bayes) or votes / 3; 0 outside M

  // Sizes every buffer once at start-up from the grid geometry and the range-image size.
  void allocate(const config::Config& config, int image_rows, int image_cols, int image_layers);
};

}  // namespace drivable::pipeline
