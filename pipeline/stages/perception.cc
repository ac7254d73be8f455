#include "pipeline/stages/perception.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "pipeline/stages/deskew.h"
#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/grid_output.h"
#include "pipeline/stages/reachable_area.h"
#include "pipeline/stages/reachable_box.h"
#include "pipeline/stages/step_filter.h"

namespace drivable::pipeline {
namespace {

std::size_t pixels_of(const Frame& frame) noexcept {
  return static_cast<std::size_t>(frame.perception.image_rows) * static_cast<std::size_t>(frame.perception.image_cols);
}

template <typename T>
std::span<T> head(std::vector<T>& v, std::size_t n) noexcept {
  return std::span<T>(v.data(), std::min(n, v.size()));
}
template <typename T>
std::span<const T> head(const std::vector<T>& v, std::size_t n) noexcept {
  return std::span<const T>(v.data(), std::min(n, v.size()));
}

PointsView scan_points(const Frame& frame) noexcept {
  const auto& im = frame.scan.image;
  const std::size_t n = pixels_of(frame);
  return PointsView{head(im.x, n), head(im.y, n), head(im.z, n), head(im.range_m, n)};
}

// Farthest distance from the vehicle origin to a grid corner, metres.
float grid_reach_m(const GridShape& g) noexcept {
  const float fx = std::max(static_cast<float>(g.vehicle_row), static_cast<float>(g.rows - g.vehicle_row)) * g.cell_m;
  const float fy = std::max(static_cast<float>(g.vehicle_col), static_cast<float>(g.cols - g.vehicle_col)) * g.cell_m;
  return std::sqrt(fx * fx + fy * fy);
}

double tilt_of(double roll_deg, double pitch_deg) noexcept { return std::hypot(roll_deg, pitch_deg); }

}  // namespace

PointsView perception_points(const Frame& frame) noexcept {
  const auto& b = frame.perception;
  if (!b.use_levelled) return scan_points(frame);
  const std::size_t n = pixels_of(frame);
  return PointsView{head(b.level_x, n), head(b.level_y, n), head(b.level_z, n), head(frame.scan.image.range_m, n)};
}

PointsView range_map_points(const Frame& frame) noexcept {
  const auto& b = frame.perception;
  if (!b.deskewed || b.use_levelled) return perception_points(frame);
  const std::size_t n = pixels_of(frame);
  return PointsView{head(b.skewed_x, n), head(b.skewed_y, n), head(b.skewed_z, n), head(frame.scan.image.range_m, n)};
}

// ---------------------------------------------------------------------------------------------------------------- mount

MountStage::MountStage(const config::Config& config, const drivers::ImageGeometry& geometry) {
  (void)geometry;
  for (const auto& s : config.sensors) mounts_.push_back(s.mount);
  reconfigure(config.perception);
}

void MountStage::reconfigure(const config::PerceptionConfig& perception) noexcept {
  estimate_enabled_ = perception.estimate_mount;
}

void MountStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  const PointsView raw = scan_points(frame);
  const std::size_t sensor = frame.scan.sensor_id;
  // A plain copy rather than an optional: avoids a -Wmaybe-uninitialized false positive of g++ 12 at -O3.
  config::Pose pose{};
  bool configured = false;
  if (sensor < mounts_.size() && mounts_[sensor].has_value()) {
    pose = *mounts_[sensor];
    configured = true;
  }

  if (frame.scan.frame == drivers::ScanFrame::kVehicle) {
    b.use_levelled = false;
    b.sensor_height_m = configured ? pose.z_m : kAssumedHeightM;
    b.sensor_tilt_deg = configured ? tilt_of(pose.roll_deg, pose.pitch_deg) : 0.0;
    if (estimate_enabled_) {
      const PlaneFit plane = fit_ground_plane(raw, fit_params_, bins_);
      if (plane.valid) {
        // The ground as seen in the vehicle frame, expressed as the sensor's height and tilt over it.
        const MountEstimate ground = mount_from_plane(plane);
        const double ground_at_sensor =
            configured ? -(plane.d + plane.nx * pose.x_m + plane.ny * pose.y_m) / plane.nz : 0.0;
        estimate_.valid = true;
        estimate_.height_m = b.sensor_height_m - ground_at_sensor;
        estimate_.roll_deg = (configured ? pose.roll_deg : 0.0) + ground.roll_deg;
        estimate_.pitch_deg = (configured ? pose.pitch_deg : 0.0) + ground.pitch_deg;
        estimate_.rms_m = plane.rms_m;
        estimate_.inliers = plane.inliers;
        if (plane_disagrees(plane, check_params_)) {
          ++disagreeing_in_row_;
          ++estimate_.disagreeing_scans;
        } else {
          disagreeing_in_row_ = 0;
        }
        estimate_.disagrees = disagreeing_in_row_ >= check_params_.scans_to_flag;
      }
    }
    b.mount = estimate_;
    return;
  }

  // Sensor frame: level the points with the estimate (or the configured pose when estimation is off).
  if (estimate_enabled_) {
    const PlaneFit plane = fit_ground_plane(raw, estimate_params_, bins_);
    const MountEstimate m = mount_from_plane(plane);
    if (m.valid && !estimate_.valid) {
      estimate_ = m;
    } else if (m.valid) {
      estimate_.height_m += kSmoothing * (m.height_m - estimate_.height_m);
      estimate_.roll_deg += kSmoothing * (m.roll_deg - estimate_.roll_deg);
      estimate_.pitch_deg += kSmoothing * (m.pitch_deg - estimate_.pitch_deg);
      estimate_.rms_m = m.rms_m;
      estimate_.inliers = m.inliers;
    }
  }
  MountEstimate use;
  if (estimate_enabled_ && estimate_.valid) {
    use = estimate_;
  } else if (configured) {
    use.valid = true;
    use.height_m = pose.z_m;
    use.roll_deg = pose.roll_deg;
    use.pitch_deg = pose.pitch_deg;
  } else {
    use.height_m = kAssumedHeightM;
  }
  level_points(raw, level_rotation(use), static_cast<float>(use.height_m), head(b.level_x, raw.size()),
               head(b.level_y, raw.size()), head(b.level_z, raw.size()));
  b.use_levelled = true;
  b.sensor_height_m = use.height_m;
  b.sensor_tilt_deg = tilt_of(use.roll_deg, use.pitch_deg);
  b.mount = estimate_;
}

// ------------------------------------------------------------------------------------------------------------ elevation

ElevationStage::ElevationStage(const config::Config& config) {
  reconfigure(config.perception);
  tall_.assign(GridShape::from(config.grid).cells(), 0);
}

void ElevationStage::reconfigure(const config::PerceptionConfig& perception) noexcept {
  obstacle_spread_m_ = static_cast<float>(perception.obstacle_spread_m);
  overhead_clearance_m_ = static_cast<float>(perception.overhead_clearance_m);
}

void ElevationStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  const CellStats stats{b.cell_min_z, b.cell_max_z, b.cell_points};
  const PointsView points = perception_points(frame);
  // A scan covers a small part of the grid (a street between walls): only the box the buffers' last scan left is
  // cleared, and only the box of this scan's cells is classified.
  const CellBox previous = b.cell_box_known ? b.cell_box : CellBox::whole(b.grid);
  CellBox occupied;
  project_points_box(points, b.grid, head(b.pixel_cell, pixels_of(frame)), stats, previous, occupied);
  if (tall_.size() == b.grid.cells()) {
    drop_and_clip_overhead(b.grid, occupied, overhead_clearance_m_, points, head(b.pixel_cell, pixels_of(frame)),
                           stats, b.overhead_scratch, tall_);
  } else {  // not the configured grid
    drop_overhead_cells(b.grid, overhead_clearance_m_, points, head(b.pixel_cell, pixels_of(frame)), stats,
                        b.overhead_scratch);
    clip_overhead_spread(points, head(std::as_const(b.pixel_cell), pixels_of(frame)), overhead_clearance_m_, stats);
  }
  classify_cells_box(stats, obstacle_spread_m_, b.grid, occupied, previous, b.cell_state);
  b.cell_box = occupied;
  b.cell_box_known = true;
}

// --------------------------------------------------------------------------------------------------------------- ground

GroundStage::GroundStage(const config::Config& config, const drivers::ImageGeometry& geometry)
    : grid_(GridShape::from(config.grid)), vegetation_scratch_(geometry.cols, grid_.cells()) {
  reconfigure(config.perception);
  columns_.assign(static_cast<std::size_t>(std::max(geometry.cols, 0)), ColumnGround{});
  low_count_.assign(grid_.cells(), 0);
  g_a_.assign(grid_.cells(), 0.0f);
  low_cells_.assign(grid_.cells(), 0);
  floor_cache_.assign(grid_.cells(), FloorEntry{});
  g_b_.assign(grid_.cells(), 0.0f);
  ring_.assign(5 * static_cast<std::size_t>(std::max(grid_.cols, 0)), 0.0f);
}

void GroundStage::reconfigure(const config::PerceptionConfig& p) noexcept {
  params_.height_limit_m = static_cast<float>(p.ground_height_limit_m);
  params_.low_band_m = static_cast<float>(p.low_point_band_m);
  params_.point_ground_m = static_cast<float>(p.point_ground_m);
  params_.offset_near = p.extremum_offset_near;
  params_.offset_far = p.extremum_offset_far;
  overhead_clearance_m_ = static_cast<float>(p.overhead_clearance_m);
  vegetation_.range_noise_m = static_cast<float>(p.vegetation_range_noise_m);
  vegetation_.max_height_m = static_cast<float>(p.vegetation_max_height_m);
}

void GroundStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  const PointsView points = perception_points(frame);
  const auto pixel_cell = head(std::as_const(b.pixel_cell), pixels_of(frame));
  low_cell_count_ = init_reference_touched(points, pixel_cell, b.cell_state, b.cell_min_z, params_, low_count_, g_a_,
                                           low_cells_, low_cell_count_);
  drop_steep_high_ground(grid_, params_.height_limit_m, kHighGroundGrade,
                         std::span<const int32_t>(low_cells_.data(), low_cell_count_), g_a_);
  // G is 0 away from the low cells: the dilation, the filter and the steps run on their box only (most of the grid
  // on a street between walls), and of the box the buffer's last scan left only the part outside it is cleared.
  const CellBox low_box = box_of_cells(std::span<const int32_t>(low_cells_.data(), low_cell_count_), grid_);
  const CellBox g_box = low_box.grown(2, grid_);  // what dilate_unknown_box writes
  fill_box_except(std::span<float>(g_b_), grid_, g_b_box_, g_box, 0.0f);
  g_b_box_ = dilate_unknown_box(g_a_, grid_, low_box, ring_, g_b_);
  const CellBox old_box = b.ground_box_known ? b.ground_box : CellBox::whole(grid_);
  fill_box_except(std::span<float>(b.ground_g), grid_, old_box, g_b_box_, 0.0f);
  extremum_filter_box(g_b_, grid_, g_b_box_, params_.offset_near, params_.offset_far, b.ground_g);
  const auto labels = head(b.point_label, pixels_of(frame));
  if (++scan_ == 0) scan_ = 1;  // 0 would disable the floor cache
  // The counts and obstacle cells lie in the cells with points (cell_box); of the last scan's only its box is cleared.
  const CellBox cells = b.cell_box_known ? b.cell_box : CellBox::whole(grid_);
  const CellBox old_counts = b.count_box_known ? b.count_box : CellBox::whole(grid_);
  fill_box_except(std::span<uint16_t>(b.cell_ground_points), grid_, old_counts, CellBox{}, uint16_t{0});
  fill_box_except(std::span<uint16_t>(b.cell_obstacle_points), grid_, old_counts, CellBox{}, uint16_t{0});
  label_refine_discount_cleared(points, pixel_cell, b.ground_g, grid_.rows, grid_.cols, b.cell_state, b.cell_min_z,
                                b.cell_max_z, params_, refine_, overhead_clearance_m_, labels, b.cell_ground_points,
                                b.cell_obstacle_points, floor_cache_, scan_);
  if (columns_.size() >= static_cast<std::size_t>(std::max(b.image_cols, 0))) {  // else not the configured image
    label_beyond_map(points, pixel_cell, b.image_rows, b.image_cols, params_, refine_, labels, columns_);
  }
  fill_box_except(std::span<uint8_t>(b.step_cell), grid_, old_box, g_b_box_, uint8_t{0});
  mark_steps_box(b.ground_g, grid_, g_b_box_, params_, b.step_cell);
  // Steps that are only the seam of two fills do not block (E11, E18): done here, with the steps, so that road and
  // reachable (side by side on two lanes, docs/runtime.md) only read step_cell.
  drop_radial_fill_steps(b.ground_g, b.cell_points, grid_, g_b_box_, params_, b.step_cell);
  // E20: short vegetation is driven over; it does not step. Its cells lie among those with returns.
  fill_box_except(std::span<uint8_t>(b.vegetation_cell), grid_, old_counts, CellBox{}, uint8_t{0});
  b.short_vegetation_cells = mark_vegetation(points, pixel_cell, b.image_rows, b.image_cols, grid_, static_cast<float>(b.sensor_height_m), b.cell_points, vegetation_, vegetation_scratch_,
                  b.vegetation_cell);
  b.ground_box = g_b_box_;
  b.ground_box_known = true;
  fill_box_except(std::span<uint8_t>(b.obstacle_cell), grid_, old_counts, cells, uint8_t{0});
  if (!cells.empty()) {
    const auto width = static_cast<std::size_t>(cells.col1 - cells.col0);
    for (int r = cells.row0; r < cells.row1; ++r) {
      const auto at = static_cast<std::size_t>(grid_.index(r, cells.col0));
      mark_obstacle_cells(std::span<const uint8_t>(b.cell_state).subspan(at, width),
                          std::span<const uint16_t>(b.cell_ground_points).subspan(at, width),
                          std::span<const uint16_t>(b.cell_obstacle_points).subspan(at, width),
                          std::span<uint8_t>(b.obstacle_cell).subspan(at, width));
    }
  }
  drop_vegetation_edges(b.ground_g, b.cell_max_z, b.vegetation_cell, vegetation_scratch_.cells(), grid_,
                        vegetation_.verge_rise_m, b.step_cell, b.obstacle_cell);
  b.count_box = cells;
  b.count_box_known = true;
}

// ----------------------------------------------------------------------------------------------------------------- road

RoadStage::RoadStage(const config::Config& config, const drivers::ImageGeometry& geometry)
    : grid_(GridShape::from(config.grid)), cols_(geometry.cols) {
  reconfigure(config.perception);
  for (int r = 0; r < geometry.rows; ++r) row_elevation_deg_.push_back(geometry.row_elevation_deg[static_cast<std::size_t>(r)]);
  max_distance_m_ = grid_reach_m(grid_);
  lut_.build(grid_, kAzimuthBins);
  const auto pixels = static_cast<std::size_t>(geometry.rows) * static_cast<std::size_t>(geometry.cols);
  s_dth_.assign(static_cast<std::size_t>(std::max(geometry.rows, 1)), 0.0f);
  boundary_.assign(5 * static_cast<std::size_t>(kAzimuthBins), 0.0f);  // road_area with E27
  stride_.assign(static_cast<std::size_t>(std::max(geometry.rows, 1)), 1);
  gaps_.assign(2 * static_cast<std::size_t>(geometry.cols), 0.0f);
  index_.assign(3 * static_cast<std::size_t>(geometry.cols), 0);
  parent_.assign(pixels, 0);
  size_.assign(pixels, 0);
  candidate_.assign(pixels, 0);
  ramp_.assign(pixels, 0);
  road_labels_.assign(pixels, 0);
  field_seeds_.assign(static_cast<std::size_t>(std::max(geometry.cols, 1)), 0);
}

void RoadStage::reconfigure(const config::PerceptionConfig& p) noexcept {
  smoothness_.angle_threshold_rad = static_cast<float>(p.angle_smoothness);
  smoothness_.neighbours = std::clamp(p.smoothness_neighbours, 1, kMaxSmoothnessNeighbours);
  distance_factor_ = static_cast<float>(p.distance_smoothness_factor);
  min_component_ = p.min_road_component;
  blind_margin_m_ = static_cast<float>(p.blind_radius_margin_m);
}

void RoadStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  const int rows = b.image_rows, cols = b.image_cols;
  if (rows != static_cast<int>(row_elevation_deg_.size()) || cols != cols_) {
    // Not the geometry this stage was built for: no road this scan (the fusion then relies on M1 and M3).
    std::fill(b.road_pixel.begin(), b.road_pixel.end(), uint8_t{0});
    std::fill(b.road_area.begin(), b.road_area.end(), uint8_t{0});
    return;
  }
  const auto height = static_cast<float>(b.sensor_height_m), tilt = static_cast<float>(b.sensor_tilt_deg);
  distance_thresholds(row_elevation_deg_, cols, height, tilt, distance_factor_, max_distance_m_, s_dth_);
  neighbour_strides(row_elevation_deg_, cols, height, 0.0f, smoothness_.min_neighbour_spacing_m, max_distance_m_,
                    stride_);
  // The gaps of Eq. 9 are then stride columns wide.
  for (std::size_t r = 0; r < s_dth_.size(); ++r) s_dth_[r] *= static_cast<float>(stride_[r]);
  const PointsView points = perception_points(frame);
  // Ground points on a step (kerb) cell are not road and block their neighbours like obstacle points (Eq. 8); points
  // outside the map (labelled from their column by the ground stage) take no part.
  const std::size_t pixels = pixels_of(frame);
  road_input_labels(head(std::as_const(b.pixel_cell), pixels), head(std::as_const(b.point_label), pixels), b.step_cell,
                    head(road_labels_, pixels));
  road_candidates(range_map_points(frame), road_labels_, rows, cols, s_dth_, stride_, smoothness_, index_, gaps_, candidate_);
  const float lowest = row_elevation_deg_.empty() ? 0.0f : *std::min_element(row_elevation_deg_.begin(), row_elevation_deg_.end());
  const float blind = blind_radius(lowest, height, blind_margin_m_, max_distance_m_);
  ComponentAnchor anchor;
  // A tilted sensor's lowest beam lands farther on one side (up to h / tan(-(lowest + tilt))): the anchor must reach it.
  anchor.radius_m = blind_radius(lowest + tilt, height, blind_margin_m_, max_distance_m_) + kAnchorReachM;
  mark_ring_ramps(points, rows, cols, ramp_);
  keep_large_components(candidate_, points, kMaxLinkStepM, rows, cols, min_component_, anchor, parent_, size_,
                        head(b.road_pixel, pixels_of(frame)), ramp_);
  const bool vegetation = b.short_vegetation_cells > 0;
  RoadGradeWalk grade_walk{grid_, b.step_cell, b.obstacle_cell, kRoadMaxGrade, 2.5f,
                           vegetation ? std::span<const uint8_t>(b.vegetation_cell) : std::span<const uint8_t>()};
  if (vegetation) grade_walk.field_seeds = field_seeds_;
  grade_walk.cell_min_z = b.cell_min_z;
  const int seeds = road_area(points, head(std::as_const(b.road_pixel), pixels_of(frame)), rows, cols, lut_, blind,
                              boundary_, b.road_area, road_labels_, &grade_walk, &grid_);
  // E21: the field beyond a verge that some walk crossed becomes road for every column that sees it.
  if (seeds > 0 && adopt_field_components(candidate_, parent_, size_, min_component_, kMinFieldSeeds,
                                          std::span<const int32_t>(field_seeds_).first(static_cast<std::size_t>(seeds)),
                                          head(b.road_pixel, pixels_of(frame))) > 0) {
    grade_walk.field_seeds = {};
    grade_walk.bridge_to_field = true;
    road_area(points, head(std::as_const(b.road_pixel), pixels_of(frame)), rows, cols, lut_, blind, boundary_,
              b.road_area, road_labels_, &grade_walk, &grid_);
  }
}

// ------------------------------------------------------------------------------------------------------------ reachable

ReachableStage::ReachableStage(const config::Config& config)
    : grid_(GridShape::from(config.grid)), half_(grid_.half()) {
  lut_.build(half_, kAzimuthBins);
  line_table_.assign(line_mask_table_size(kAzimuthBins), 0.0f);
  const std::size_t n = half_.cells();
  for (auto* v : {&ground_, &obstacle_, &mask_, &closed_, &reach_, &visited_}) v->assign(n, 0);
  scratch_.assign(close_mask_box_scratch(half_), 0);
  queue_.assign(n, 0);
  blocked_.assign(grid_.cells(), 0);
  edge_scratch_.assign(grow_edges_scratch(grid_), 0);
  const auto side = static_cast<std::size_t>(2 * static_cast<int>(kMaxClosingCells) + 1);
  offsets_.assign(side * side, {0, 0});
  reconfigure(config.perception);
}

void ReachableStage::reconfigure(const config::PerceptionConfig& p) noexcept {
  const float radius_cells = std::min(kMaxClosingCells, static_cast<float>(p.obstacle_closing_m) / half_.cell_m);
  offset_count_ = fill_disc_offsets(radius_cells, offsets_);
}

void ReachableStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  // Every set cell of the inputs lies in the boxes the elevation and ground stages leave (cell states and obstacle
  // cells in cell_box = count_box, steps in ground_box; a street between walls is a few percent of the grid). The
  // passes run on the half cells of that box and the vehicle cell, grown so that the line mask and its closing fit
  // (reachable_box.h); the stage's own buffers are stale outside it and never read there.
  const CellBox whole = CellBox::whole(grid_);
  const CellBox cells = box_union(b.cell_box_known ? b.cell_box : whole, b.count_box_known ? b.count_box : whole);
  const CellBox data = box_union(cells, b.ground_box_known ? b.ground_box : whole);
  const CellBox vehicle{half_.vehicle_row, half_.vehicle_row + 1, half_.vehicle_col, half_.vehicle_col + 1};
  const CellBox box = box_union(half_box(data, half_), vehicle).grown(line_mask_margin(half_, lut_) + 1, half_);
  const CellBox full = full_box(box, grid_);
  // Step 1: mask from the ground cells (in reach_mask until the upsampled mask replaces it). Obstacles for
  // reachability (step 2): obstacle cells and steps (kerbs), kept at full resolution for E16.
  reach_inputs_box(b.cell_state, b.obstacle_cell, b.step_cell, grid_, full, b.reach_mask, blocked_);
  downsample_any_box(b.reach_mask, grid_, ground_, half_, box);
  line_mask_box(ground_, lut_, half_, box, line_table_, mask_);
  close_mask_box(mask_, half_, box, scratch_);
  // Step 2: obstacles clustered and closed.
  downsample_any_box(blocked_, grid_, obstacle_, half_, box);
  close_obstacles_box(obstacle_, half_, box, std::span<const std::pair<int, int>>(offsets_.data(), offset_count_),
                      visited_, queue_, closed_);
  // Step 3: forward flood fill, then back to full resolution (the frame's grids written whole).
  forward_flood_fill_box(mask_, closed_, half_, box, queue_, reach_);
  upsample_box(reach_, half_, box, b.reachable, grid_);
  upsample_box(mask_, half_, box, b.reach_mask, grid_);
  grow_reachable_edges_box(b.reachable, b.reach_mask, blocked_, closed_, obstacle_, grid_, half_, full, kEdgePasses,
                           edge_scratch_);
}

// --------------------------------------------------------------------------------------------------------------- fusion

FusionStage::FusionStage(const config::Config& config) : grid_(GridShape::from(config.grid)) {
  reconfigure(config.perception);
  current_ = Posteriors::uniform(kInitialRight);
  history_[0] = current_;
  history_size_ = 1;
  history_next_ = 1 % window_;
  previous_.assign(grid_.cells(), 0);
}

void FusionStage::reconfigure(const config::PerceptionConfig& p) noexcept {
  method_ = p.fusion;
  lambda_ = p.fusion_lambda;
  min_p_ = p.posterior_min;
  max_p_ = p.posterior_max;
  window_ = std::clamp(p.posterior_window, 1, kMaxWindow);
  if (history_size_ > window_) {
    history_size_ = window_;
    history_next_ = 0;
  }
  history_next_ %= window_;
}

void FusionStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  // M1 can be set only where the moved previous area lands, M2 and M3 only in the box of their set cells (found by a
  // scan: the road and reachable stages record no box). Every pass runs on that box; of the frame's older buffers
  // only their box is cleared.
  const CellBox whole = CellBox::whole(grid_);
  const CellBox old = b.fused_box_known ? b.fused_box : whole;
  CellBox moved;
  if (has_previous_) {
    moved = move_previous_box(previous_, grid_, PlanarMotion::between(previous_pose_, frame.pose), previous_box_,
                              b.previous_moved);
  }
  fill_box_except(std::span<uint8_t>(b.previous_moved), grid_, old, moved, uint8_t{0});
  const CellBox box = box_union(moved, set_cells_box(b.road_area, b.reachable, grid_, whole));
  fill_box_except(std::span<uint8_t>(b.drivable), grid_, old, box, uint8_t{0});
  fill_box_except(std::span<float>(b.drivable_probability), grid_, old, box, 0.0f);
  if (method_ == config::FusionMethod::kBayes) {
    FusionCounts counts;
    bayes_decide_box(b.previous_moved, b.road_area, b.reachable, grid_, box, current_, lambda_, b.drivable,
                     b.drivable_probability, counts);
    history_[static_cast<std::size_t>(history_next_)] = estimate_posteriors(counts, min_p_, max_p_);
    history_next_ = (history_next_ + 1) % window_;
    history_size_ = std::min(history_size_ + 1, window_);
    current_ = mean_posteriors(std::span<const Posteriors>(history_.data(), static_cast<std::size_t>(history_size_)));
  } else {
    const int v_th = method_ == config::FusionMethod::kVote2 ? 2 : 3;
    vote_decide_box(b.previous_moved, b.road_area, b.reachable, grid_, box, v_th, b.drivable, b.drivable_probability);
  }
  b.fused_box = box;
  b.fused_box_known = true;
  // The kept area: the old one cleared, the new one copied, in their boxes only.
  fill_box_except(std::span<uint8_t>(previous_), grid_, previous_box_, box, uint8_t{0});
  for (int r = box.row0; r < box.row1; ++r) {
    const auto at = static_cast<std::size_t>(grid_.index(r, box.col0));
    std::copy_n(b.drivable.data() + at, box.col1 - box.col0, previous_.data() + at);
  }
  previous_box_ = set_cells_box(previous_, {}, grid_, box);
  previous_pose_ = frame.pose;
  has_previous_ = true;
}

// ----------------------------------------------------------------------------------------------------------------- grid

GridStage::GridStage(const config::Config& config)
    : height_limit_m_(static_cast<float>(config.perception.ground_height_limit_m)) {}

void GridStage::reconfigure(const config::PerceptionConfig& p) noexcept {
  height_limit_m_ = static_cast<float>(p.ground_height_limit_m);
}

void GridStage::process(Frame& frame) noexcept {
  auto& b = frame.perception;
  if (frame.grid.cells() != b.grid.cells()) {  // not the perception grid: no box applies
    write_output_grid(b, height_limit_m_, frame.grid);
    b.output_box_known = b.grid_height_box_known = false;
    return;
  }
  const CellBox whole = CellBox::whole(b.grid);
  const OutputBoxes previous{b.output_box_known ? b.output_box : whole,
                             b.grid_height_box_known ? b.grid_height_box : whole};
  const OutputBoxes written = write_output_grid_boxes(b, height_limit_m_, previous, frame.grid);
  b.output_box = written.classes;
  b.output_box_known = true;
  b.grid_height_box = written.heights;
  b.grid_height_box_known = true;
}

// ---------------------------------------------------------------------------------------------------------------- chain

StageList make_perception_stages(const config::Config& config, const drivers::ImageGeometry& geometry) {
  StageList stages;
  stages.push_back(std::make_unique<DeskewStage>(geometry.cols));
  stages.push_back(std::make_unique<MountStage>(config, geometry));
  stages.push_back(std::make_unique<ElevationStage>(config));
  stages.push_back(std::make_unique<GroundStage>(config, geometry));
  stages.push_back(std::make_unique<RoadStage>(config, geometry));
  stages.push_back(std::make_unique<ReachableStage>(config));
  stages.push_back(std::make_unique<FusionStage>(config));
  stages.push_back(std::make_unique<GridStage>(config));
  return stages;
}

void run_stages(StageList& stages, Frame& frame) noexcept {
  for (auto& stage : stages) stage->process(frame);
}

}  // namespace drivable::pipeline
