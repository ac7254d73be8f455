// The drivable-area method of the double-projection paper as pipeline stages, in order:
//   mount -> elevation -> ground -> road -> reachable -> fusion -> grid
// Each stage is a thin Stage wrapper over the plain functions of its unit (elevation_map.h, ground_model.h,
// road_labelling.h, reachable_area.h, fusion.h, grid_output.h, mount_estimator.h); scratch is allocated in the
// constructors, process() allocates nothing. Stages that keep state across scans (mount, fusion) must see the scans
// of one sensor in order.
#pragma once

#include <array>
#include <optional>
#include <string_view>
#include <vector>

#include "config/config.h"
#include "drivers/common/scan_assembler.h"
#include "pipeline/stages/fusion.h"
#include "pipeline/stages/ground_refine.h"
#include "pipeline/stages/overhead.h"
#include "pipeline/stages/ground_model.h"
#include "pipeline/stages/mount_estimator.h"
#include "pipeline/stages/polar.h"
#include "pipeline/stages/road_labelling.h"
#include "pipeline/stages/stage.h"
#include "pipeline/stages/vegetation.h"

namespace drivable::pipeline {

// The points the stages use this scan: layer 0 of the scan, or its levelled copy (PerceptionBuffers::use_levelled).
[[nodiscard]] PointsView perception_points(const Frame& frame) noexcept;
// The points for smoothness along a beam (Eq. 9): the scan as delivered when the deskew stage moved it (the moved
// scan jumps at the seam), else perception_points.
[[nodiscard]] PointsView range_map_points(const Frame& frame) noexcept;

// Mount: in the sensor frame, estimates height / roll / pitch from the ground and levels the points; in the vehicle
// frame, checks the configured pose against the ground (MountEstimate::disagrees).
class MountStage final : public Stage {
 public:
  MountStage(const config::Config& config, const drivers::ImageGeometry& geometry);
  [[nodiscard]] std::string_view name() const noexcept override { return "mount"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;
  [[nodiscard]] const MountEstimate& estimate() const noexcept { return estimate_; }

  static constexpr double kAssumedHeightM = 1.7;  // used until a first estimate exists (sensor frame, no pose)
  static constexpr double kSmoothing = 0.3;       // weight of a new estimate in the running one

 private:
  std::vector<std::optional<config::Pose>> mounts_;  // by sensor id
  bool estimate_enabled_ = true;
  PlaneFitParams fit_params_;                          // the configured-pose check (vehicle frame)
  PlaneFitParams estimate_params_{.search_tilt_deg = 16.0f};  // the estimate (sensor frame): tilt search, E13
  MountCheckParams check_params_;
  MountEstimate estimate_;
  int disagreeing_in_row_ = 0;
  std::array<int32_t, kPlaneBins> bins_{};
};

// Elevation map: Eq. 2 projection and the Max-Min cell classes.
class ElevationStage final : public Stage {
 public:
  explicit ElevationStage(const config::Config& config);
  [[nodiscard]] std::string_view name() const noexcept override { return "elevation"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;

 private:
  float obstacle_spread_m_ = 0.15f;
  float overhead_clearance_m_ = 2.5f;
  std::vector<uint8_t> tall_;  // drop_and_clip_overhead scratch, one per cell
};

// Ground model (Eqs. 5-7) and point labels (Eq. 4); also the obstacle cells used downstream.
class GroundStage final : public Stage {
 public:
  GroundStage(const config::Config& config, const drivers::ImageGeometry& geometry);
  [[nodiscard]] std::string_view name() const noexcept override { return "ground"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;

 private:
  GridShape grid_;
  GroundModelParams params_;
  std::vector<uint16_t> low_count_;
  std::vector<float> g_a_, g_b_;
  CellBox g_b_box_;          // g_b_ is 0 outside this box (the dilation's output box of the last scan)
  std::vector<float> ring_;  // dilate_unknown_box scratch, five grid rows
  std::vector<int32_t> low_cells_;  // cells where low_count_ / g_a_ are non-zero (init_reference_touched)
  std::size_t low_cell_count_ = 0;
  GroundRefineParams refine_;
  float overhead_clearance_m_ = 2.5f;
  std::vector<FloorEntry> floor_cache_;  // label_and_refine_points, one per cell
  uint32_t scan_ = 0;
  std::vector<ColumnGround> columns_;  // label_beyond_map scratch, one per image column
  VegetationParams vegetation_;
  VegetationScratch vegetation_scratch_;
};

// Road labelling (Eqs. 8-9, components) and the road area M2 with the blind circle.
class RoadStage final : public Stage {
 public:
  RoadStage(const config::Config& config, const drivers::ImageGeometry& geometry);
  [[nodiscard]] std::string_view name() const noexcept override { return "road"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;

  static constexpr int kAzimuthBins = 720;  // road-area polygon resolution, 0.5 degree
  static constexpr float kAnchorReachM = 3.0f;  // road components must touch z = 0 within blind radius + this

 private:
  GridShape grid_;
  std::vector<float> row_elevation_deg_;
  int cols_ = 0;
  float max_distance_m_ = 0.0f;
  SmoothnessParams smoothness_;
  float distance_factor_ = 1.75f;
  int min_component_ = 200;
  float blind_margin_m_ = 0.5f;
  PolarLut lut_;
  std::vector<float> s_dth_, boundary_, gaps_;
  std::vector<int32_t> stride_, index_, parent_, size_;
  std::vector<int32_t> field_seeds_;  // E21: one per column
  std::vector<uint8_t> candidate_, road_labels_, ramp_;
};

// Reachable area M3 (Section 3.1) on the half-resolution grid.
class ReachableStage final : public Stage {
 public:
  explicit ReachableStage(const config::Config& config);
  [[nodiscard]] std::string_view name() const noexcept override { return "reachable"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;

  static constexpr int kAzimuthBins = 1440;  // line-mask resolution, 0.25 degree
  static constexpr float kMaxClosingCells = 16.0f;  // d_th limit (6.4 m at 0.4 m cells): sizes the offset table
  static constexpr int kEdgePasses = 2;             // E16: full cells won back at each obstacle (a half cell is two)

 private:
  GridShape grid_, half_;
  PolarLut lut_;
  std::vector<std::pair<int, int>> offsets_;  // capacity for kMaxClosingCells, filled by reconfigure
  std::size_t offset_count_ = 0;
  std::vector<float> line_table_;  // line_mask_box: the bins' farthest ground cells and their range maxima
  std::vector<uint8_t> ground_, obstacle_, mask_, closed_, reach_, visited_, scratch_;
  std::vector<uint8_t> blocked_, edge_scratch_;  // full resolution, grow_reachable_edges
  std::vector<int32_t> queue_;
};

// Fusion of M1..M4 (Bayes, Eqs. 24-30) or voting (Eq. 32); keeps the last drivable area and the posteriors.
class FusionStage final : public Stage {
 public:
  explicit FusionStage(const config::Config& config);
  [[nodiscard]] std::string_view name() const noexcept override { return "fusion"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;
  [[nodiscard]] const Posteriors& posteriors() const noexcept { return current_; }

  static constexpr double kInitialRight = 0.7;  // start value of every posterior (docs/perception.md)
  static constexpr int kMaxWindow = 16;

 private:
  GridShape grid_;
  config::FusionMethod method_;
  double lambda_, min_p_, max_p_;
  int window_;
  Posteriors current_;
  std::array<Posteriors, kMaxWindow> history_{};
  int history_size_ = 0, history_next_ = 0;
  std::vector<uint8_t> previous_;
  CellBox previous_box_;  // previous_ is 0 outside this box (the set cells of the last drivable area)
  EgoPose previous_pose_;
  bool has_previous_ = false;
};

// Output grid (frame.grid).
class GridStage final : public Stage {
 public:
  explicit GridStage(const config::Config& config);
  [[nodiscard]] std::string_view name() const noexcept override { return "grid"; }
  void process(Frame& frame) noexcept override;
  void reconfigure(const config::PerceptionConfig& perception) noexcept override;

 private:
  float height_limit_m_;
};

// The whole chain in order (the runtime calls this once at start-up).
StageList make_perception_stages(const config::Config& config, const drivers::ImageGeometry& geometry);

// Runs every stage on `frame` in order (tools, tests, replay without the runtime).
void run_stages(StageList& stages, Frame& frame) noexcept;

}  // namespace drivable::pipeline
