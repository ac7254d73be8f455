// Sensor height and tilt over the ground from the scan itself (a robust plane fit of the lowest points around the
// sensor), the level transform built from it, and the check of a configured mounting pose against the ground.
// The paper assumes a known mount; this unit makes the method hold for mounting heights 0.5-2.5 m and tilts up to
// 15 degrees without a configured pose (choices in docs/perception.md).
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/front_simd.h"

namespace drivable::pipeline {

// Plane n . p + d = 0 with |n| = 1 and n_z > 0 (points in the frame of the input: d > 0 when the ground lies below
// the origin, and then d is the height of the origin over the plane).
struct PlaneFit {
  bool valid = false;
  float nx = 0.0f, ny = 0.0f, nz = 1.0f, d = 0.0f;
  float rms_m = 0.0f;
  int inliers = 0;
};

struct PlaneFitParams {
  float min_distance_m = 1.5f;   // horizontal distance band of the candidates around the origin, metres
  float max_distance_m = 30.0f;
  float max_tilt_deg = 25.0f;    // planes steeper than this are rejected (supported tilt 15 deg plus margin)
  int min_inliers = 20;
  // > 0: the fit starts from vote_ground_plane over tilts up to this (degrees) instead of the nearest rings' fit
  // (the estimate without a configured mount; choice in docs/perception.md).
  float search_tilt_deg = 0.0f;
};

inline constexpr int kPlaneSectors = 36;  // 10-degree sectors
inline constexpr int kPlaneRings = 29;    // 1-metre rings from min_distance_m
inline constexpr int kPlaneBins = kPlaneSectors * kPlaneRings;

// Picks the lowest return of every polar bin (sector x ring) as a ground candidate and fits a plane to them by
// iterated trimmed least squares (principal axis of the inliers, weighted by 1 / horizontal distance^2): first on the two nearest populated rings of each
// sector (inlier bands 0.25, 0.12, 0.06 m), then on all candidates (bands 0.08, 0.05, 0.03 m).
// `bin_best` is scratch of kPlaneBins entries; on return it holds the candidate (lowest return) of every bin, -1 for
// an empty bin. A point whose horizontal distance is NaN is no candidate.
PlaneFit fit_ground_plane(const PointsView& points, const PlaneFitParams& params,
                          std::span<int32_t, kPlaneBins> bin_best) noexcept;
// fit_ground_plane with the kernel `simd` for the candidate bins (front_simd.h; the other one uses the best): every
// kernel gives the same bins, candidates and plane bit for bit.
PlaneFit fit_ground_plane(const PointsView& points, const PlaneFitParams& params,
                          std::span<int32_t, kPlaneBins> bin_best, FrontSimd simd) noexcept;

// Robust start of the fit (extension E13, docs/perception.md): for every tilt (roll, pitch) on a grid up to
// `max_tilt_deg` (2-degree steps, then 0.5-degree steps around the best), the candidates vote for the sensor height
// over the plane of that tilt through them (4 cm bins, 0.2-4 m, weight 1 / horizontal distance); the tilt whose
// best 3-bin window gathers the most weight wins. Of its height bins, the *lowest plane* (largest height) whose
// window has at least kLowerPlaneShare of the best window's weight is returned: the vehicle stands on the road, not
// on the raised sidewalks beside it, which the rings of a sparse sensor often hit more. Invalid with fewer than 3
// candidates. `candidates` are indices into `points` (-1 = none), e.g. the bins of fit_ground_plane.
inline constexpr float kLowerPlaneShare = 0.5f;
PlaneFit vote_ground_plane(const PointsView& points, std::span<const int32_t> candidates, float max_tilt_deg) noexcept;
// vote_ground_plane with the kernel `simd` for the height bins (front_simd.h): the same plane bit for bit.
PlaneFit vote_ground_plane(const PointsView& points, std::span<const int32_t> candidates, float max_tilt_deg,
                           FrontSimd simd) noexcept;

// Height, roll and pitch of the sensor over a plane fitted in the sensor frame (config::Pose convention: the
// sensor-to-level rotation is Ry(pitch) * Rx(roll)).
MountEstimate mount_from_plane(const PlaneFit& plane) noexcept;

// Row-major 3 x 3 rotation sensor -> level for the estimate (yaw 0).
std::array<float, 9> level_rotation(const MountEstimate& mount) noexcept;

// p_level = R p + (0, 0, height): the ground plane becomes z = 0. Pixels without a return are copied as they are.
void level_points(const PointsView& points, const std::array<float, 9>& rotation, float height_m,
                  std::span<float> x, std::span<float> y, std::span<float> z) noexcept;
// level_points with the kernel `simd` (front_simd.h): the same coordinates bit for bit.
void level_points(const PointsView& points, const std::array<float, 9>& rotation, float height_m,
                  std::span<float> x, std::span<float> y, std::span<float> z, FrontSimd simd) noexcept;

// Tolerances of the configured-pose check: ground height at the vehicle origin and ground tilt.
struct MountCheckParams {
  float height_tolerance_m = 0.2f;
  float tilt_tolerance_deg = 3.0f;
  int scans_to_flag = 10;  // consecutive disagreeing scans before MountEstimate::disagrees is raised
};

// True when a plane fitted in the vehicle frame is not z = 0 within the tolerances.
[[nodiscard]] bool plane_disagrees(const PlaneFit& plane, const MountCheckParams& params) noexcept;

}  // namespace drivable::pipeline
