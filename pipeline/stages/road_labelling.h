// Road labelling on the range map (double-projection paper, Section 4): the ground-model constraint on a point and
// its four range-map neighbours (Eq. 8), the distance and angle smoothness along the beam (Eq. 9), connected
// components on the range map (large ones are road), and the road area M2 in the grid with the blind circle
// (Fig. 7). Range-map index = row * cols + col, rows = beams by ascending elevation, columns wrap around.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "pipeline/stages/elevation_map.h"
#include "pipeline/stages/polar.h"
#include "pipeline/stages/road_candidates.h"
#include "pipeline/stages/vegetation.h"

namespace drivable::pipeline {

// Extension (docs/perception.md): two range-map neighbours are connected only when their heights differ by at most
// this, so a road and a raised sidewalk beside it do not merge through the beams that see both.
inline constexpr float kMaxLinkStepM = 0.1f;

// Horizontal distance (metres) at which a beam of elevation `elevation_deg` meets flat ground `height_m` below the
// sensor; `max_distance_m` for beams that do not point down enough to meet it within that distance.
[[nodiscard]] float flat_ground_distance(float elevation_deg, float height_m, float max_distance_m) noexcept;

// Per-beam S_dth (metres): `factor` times the spacing of two adjacent measurements (one column apart) of the beam on
// flat ground, for a sensor `height_m` above the ground and tilted up to `tilt_deg` (the larger spacing of the
// beam's elevation +- tilt is used).
void distance_thresholds(std::span<const float> row_elevation_deg, int cols, float height_m, float tilt_deg,
                         float factor, float max_distance_m, std::span<float> s_dth) noexcept;

// Per-beam column stride of the Eq. 9 neighbours: the smallest stride >= 1 whose flat-ground spacing (the smaller of
// elevation +- tilt) reaches `min_spacing_m`, capped at `max_stride`.
void neighbour_strides(std::span<const float> row_elevation_deg, int cols, float height_m, float tilt_deg,
                       float min_spacing_m, float max_distance_m, std::span<int32_t> stride) noexcept;

// Blind circle radius (metres): where the lowest beam of a level sensor meets the ground, plus `margin_m`.
// (A tilted sensor sees nearer on one side and farther on the other; road_area clips the circle per direction.)
[[nodiscard]] float blind_radius(float lowest_elevation_deg, float height_m, float margin_m,
                                 float max_distance_m) noexcept;

// Extension (docs/perception.md): a road component must reach the ground the vehicle stands on. Strongest anchor:
// a point in the corridor ahead of or behind the vehicle (|y| <= corridor_half_width_m, within radius_m) whose
// height stays within band_m + corridor_grade * |x| of z = 0 (the road the vehicle stands on runs along its
// heading, and the body pitches over rough ground and grade changes); flat ground beside the road, beyond a sidewalk
// hidden in the blind circle, is only met sideways. Weaker anchor: any point within radius_m at |z| <= band_m.
// The strongest anchor any large component has selects the components kept; with none, every large component is
// kept (paper behaviour).
struct ComponentAnchor {
  float radius_m = 10.0f;
  float band_m = 0.06f;
  float corridor_half_width_m = 1.5f;
  float corridor_grade = 0.15f;
};

// 4-connected components of the candidates on the range map (columns wrap; neighbours whose z differ by more than
// `max_step_m` are not connected); pixels of components with at least `min_pixels` pixels that touch the anchor
// become road. `parent` and `size` are scratch of rows * cols entries. Returns the road pixels.
// Extension E23 (docs/perception.md): with `ramp` (mark_ring_ramps) given, a link across rings needs heights within
// kMaxRampLinkStepM when its lower pixel is a ramp pixel, or its higher one a kRampBothWays pixel. A ring climbing a
// kerb face has returns at every height between road and sidewalk, each within kMaxLinkStepM of both.
int keep_large_components(std::span<const uint8_t> candidate, const PointsView& points, float max_step_m, int rows,
                          int cols, int min_pixels, const ComponentAnchor& anchor, std::span<int32_t> parent,
                          std::span<int32_t> size, std::span<uint8_t> road,
                          std::span<const uint8_t> ramp = {}) noexcept;

// E23: ramp[i] != 0 where the ring climbs: the returns kRampHalfSpan columns before and after pixel i (same row)
// differ in height by more than kRampRiseM. kRampBothWays within kRampBothWaysRangeM of the sensor, kRampBelowOnly
// beyond: far out, the foot of a face is often a column's last return on the road, and the only link that carries the
// road up to the face is from the ring below. rows * cols entries; the first and last kRampHalfSpan columns are 0.
inline constexpr std::size_t kRampHalfSpan = 2;
inline constexpr float kRampRiseM = 0.025f;
inline constexpr float kMaxRampLinkStepM = 0.035f;
inline constexpr float kRampBothWaysRangeM = 20.0f;
inline constexpr uint8_t kRampBelowOnly = 1, kRampBothWays = 2;
void mark_ring_ramps(const PointsView& points, int rows, int cols, std::span<uint8_t> ramp) noexcept;

// Road area M2 ("road points connected end to end", Fig. 7): in every range-map column the road points met from the
// lowest beam upwards until the first return that is not road (a kerb face, an obstacle) give the column's reach;
// per azimuth bin the farthest reach (runs of up to kRoadGapBins empty bins take the nearer of their two ends);
// every cell up to that distance, plus the blind circle clipped per bin to the nearest return of the bin (with a
// tilted sensor the unseen area is not a circle; docs/perception.md). `scratch` has 2 * lut.bins entries.
// Extension (docs/perception.md, E8): with `point_label` given, the walk steps over up to kRoadWalkSkip returns in a
// row that are ground (PointLabel::kGround) but not road, when the next road point is within kMaxLinkStepM of the
// height of the last one: one point that misses Eq. 8 or 9 no longer ends the road there.
// Extension E12 (docs/perception.md): with `grade` given too, after the first road point the walk also goes on over
// ground points that are not road, while each rises or falls from the last walk point by at most
// max(kMaxLinkStepM, grade->max_grade x their horizontal distance) and no step or obstacle cell lies on the straight
// line between them, and the point lies in the corridor ahead of or behind the vehicle: the road going on up or down
// a grade, where the rings are metres apart and the range-map links of E3 break. Off the corridor two sparse rings
// cannot tell a grade from a kerb the rings cross at a shallow angle (the sidewalk beyond), so there it stops.
// Extension E29 (docs/perception.md): unless the point, the last walk point when it lies off the corridor too, and
// the lowest returns of the cells between them (grade->cell_min_z) lie at the height of the corridor's grade at
// their x (GradeProfile, built here from `point_label`).
// Extension E14 (docs/perception.md): with `point_label` given, obstacle returns pause the walk instead of ending
// it when they stand at least kOccluderMinRiseM above the last road point (a parked car, a pole, a person; a kerb
// face is lower, a ditch's wall lies below and ends the walk); the first return past them goes on with the walk if
// it is road or ground within kMaxLinkStepM of the last road point's height, else the walk ends there. The cells
// the obstacle covers stay out of the output through the obstacle layer and M3.
// Extension E27 (docs/perception.md): with `scratch` of 5 * lut.bins entries, the first pause of a column that hides
// more than kOccludedGapM (a parked car's shadow) resumes the walk too, up to kOccludedHoleM past the last road point,
// and the hidden interval, from the road's edge before the occluder (as E15 and E30 put it) to the return that resumed the
// walk, is left out of the area: per bin the interval that no column of the bin covers (the columns' intervals
// intersected, less the reach of the bin's columns without one). A second long pause ends the walk.
// Extension E30 (docs/perception.md): with `point_label` given, where the walk ends at a standing face (the return
// that ended it is an obstacle return, and it or a later return of the column within kFaceDepthM of its horizontal
// distance stands kOccluderMinRiseM above the last road point: a wall, a car's side, a pallet), the reach is the
// face's distance (its foot), at most kRoadEdgeMaxGapM past the last road point, instead of E15's half way; a walk
// paused at such a face until its column ends stops there too (before, it ended at the last road point).
// Extension E20 (docs/perception.md): with grade->vegetation_cell given, short vegetation is driven over: a vegetation
// return extends the reach (after a road point, or as the first return of its column when the first
// kVegetationStartReturns are: the verge beside the blind circle), and from then on the walk goes on over ground points at a drivable grade as in E12 but off the corridor
// too: the field beyond the verge, which no kerb separates from the road. Returns that are not vegetation are
// stepped over when short vegetation follows within kVegetationEdgeM (the verge's face and first tufts look like a
// kerb; a sidewalk beyond a kerb is no vegetation). Tall vegetation ends the walk.
inline constexpr float kRoadMaxGrade = 0.2f;  // 11 degrees: what a road vehicle climbs
struct RoadGradeWalk {
  GridShape grid;
  std::span<const uint8_t> step_cell, obstacle_cell;
  float max_grade = 0.2f;
  float corridor_half_width_m = 2.5f;  // only points with |y| within this (the vehicle's path ahead and behind)
  // E20: per grid cell, kShortVegetation / kTallVegetation (vegetation.h) or 0; empty = none known.
  std::span<const uint8_t> vegetation_cell;
  [[nodiscard]] uint8_t vegetation_at(float x, float y) const noexcept {
    if (vegetation_cell.empty()) return 0;
    const int cell = grid.cell_of(x, y);
    return cell < 0 ? uint8_t{0} : vegetation_cell[static_cast<std::size_t>(cell)];
  }
  // E21 (docs/perception.md), first walk: the first ground pixel each column's walk accepts past short vegetation
  // (a point of the field beyond a verge) is written here, at most one per column; empty = not recorded.
  std::span<int32_t> field_seeds{};
  // E21, second walk: pixels with road value kFieldRoad (the field's components, adopt_field_components) are reached
  // over a bridge of ground and short-vegetation returns, from the start of a column or where its walk would end.
  bool bridge_to_field = false;
  // E29: per grid cell the lowest return (metres, +inf where empty); empty = the returns aside are not checked.
  std::span<const float> cell_min_z{};
};
// Extension E29 (docs/perception.md): the corridor's grade carried across the road. The road's height along the
// vehicle's x axis, from the ground returns (point_label kGround) within kGradeProfileHalfWidthM of it (the path
// the vehicle's body sweeps, on the road it stands on): per bin of kGradeProfileBinM along x the lowest of them.
// Not the whole corridor: a sidewalk 2 m aside lies in it, and a ring meets the raised sidewalk metres nearer than
// the road beside it, so some bins would hold only sidewalk returns.
// Off the corridor the grade walk (E12) accepts a ground point when it, the last walk point if that lies off the
// corridor too, and the lowest returns of the cells between them all lie within kGradeProfileTolM of this height
// at their x: the grade runs along the road, and a ring crossing the road aside meets the surface at the height it
// has where the ring crosses the vehicle's path; a sidewalk or a kerb top stands a kerb (0.12-0.15 m) above it.
inline constexpr float kGradeProfileBinM = 0.5f;
inline constexpr float kGradeProfileHalfWidthM = 1.0f;  // the vehicle's half width
inline constexpr int kGradeProfileBins = 512;       // x within +-128 m
inline constexpr float kGradeProfileMaxGapM = 5.0f;  // interpolate between two samples at most this far apart
inline constexpr float kGradeProfileNearM = 0.5f;    // or take one sample this close
inline constexpr float kGradeProfileTolM = 0.06f;    // E1's step: half a kerb
struct GradeProfile {
  std::array<float, kGradeProfileBins> x{}, z{};  // per bin: x and height of its lowest ground return
  std::array<uint8_t, kGradeProfileBins> known{};
  // Per bin: the nearest known bin at or below it, and at or above it (-1: none); filled by build for height_at.
  std::array<int16_t, kGradeProfileBins> below{}, above{};
  // Fills the profile from the ground returns with |y| <= half_width_m.
  void build(const PointsView& points, std::span<const uint8_t> point_label, float half_width_m) noexcept;
  // The road's height at x: linear between the nearest samples at or below and at or above x when they lie at most
  // kGradeProfileMaxGapM apart, else the nearest sample within kGradeProfileNearM; false when there is neither.
  [[nodiscard]] bool height_at(float qx, float& qz) const noexcept;
};
// Extension E28 (docs/perception.md): a road point of the walk that lies off the corridor, departs by more than
// kKerbResidualM from the height the column's grade so far predicts for it, and is reached over a step cell (the
// straight line from the last walk point to it crosses one) is past a kerb: the walk ends there. On a sparse sensor
// the rings are metres apart and the road component can hold a sidewalk (a ring climbing the kerb face links both
// levels), so the walk met a road point on the sidewalk and went on over it; the grid's step layer saw the kerb.
// The grade so far (walk_slope): from a walk point of the column, `back`, to the last one; `back` moves up to the last
// walk point each time the walk has gone kKerbSlopeBaseM or more past it.
inline constexpr float kKerbResidualM = 0.03f;
inline constexpr float kKerbSlopeBaseM = 1.0f;
inline constexpr float kKerbSlopeMinRunM = 0.5f;
struct WalkPoint {
  float x = 0.0f, y = 0.0f, z = 0.0f;
};
// The grade (rise per metre) from `back` to `last`, clamped to +-kRoadMaxGrade; 0 when they lie closer than
// kKerbSlopeMinRunM (two returns that close give the range noise, not a grade).
[[nodiscard]] float walk_slope(const WalkPoint& back, const WalkPoint& last) noexcept;
// Whether the walk's next road point q, after the walk point `last` on a grade `slope`, is past a kerb (E28).
[[nodiscard]] bool walk_meets_kerb(const RoadGradeWalk& walk, const WalkPoint& last, float slope,
                                   const WalkPoint& q) noexcept;
// E21: road value of a pixel of an adopted field component (road pixels are 1).
inline constexpr uint8_t kFieldRoad = 2;
inline constexpr float kFieldBridgeM = 15.0f;  // E21: the longest bridge to a field pixel (a 3 m verge crossed at 12 deg)
inline constexpr int kRoadGapBins = 3;
inline constexpr float kRoadEdgeMaxGapM = 2.0f;  // E15: the reach grows by at most this towards the stopping return
inline constexpr float kOccludedGapM = 10.0f;       // E14: the road resumes at most this far past the last road point
inline constexpr float kOccludedHoleM = 40.0f;      // E27: or this far, with the hidden interval left out of the area
inline constexpr float kFaceDepthM = 0.3f;          // E30: returns of one vertical face lie this close in distance
inline constexpr float kOccluderMinRiseM = 0.25f;  // E14: an occluder stands this far above the road (a kerb does not)
inline constexpr int kRoadWalkSkip = 2;
inline constexpr float kVegetationEdgeM = 1.5f;   // E20: a verge's face and first tufts span at most this
inline constexpr int kVegetationStartReturns = 3;  // E20: a column starts in vegetation on this many returns
// With `lut_grid` (the grid `lut` was built for) the cells are filled by fill_within_reach (road_area_fill.h), which
// skips the lookups of the cells outside the box the reach allows; the same area.
// Returns the number of field seeds written (E21; 0 without grade->field_seeds).
int road_area(const PointsView& points, std::span<const uint8_t> road, int rows, int cols, const PolarLut& lut,
              float blind_radius_m, std::span<float> scratch, std::span<uint8_t> area,
              std::span<const uint8_t> point_label = {}, const RoadGradeWalk* grade = nullptr,
              const GridShape* lut_grid = nullptr) noexcept;

// E21 (docs/perception.md): the road candidates' components (parent and size as keep_large_components left them)
// with at least min_pixels pixels that hold at least min_seeds field seeds and are not road become road with value
// kFieldRoad: the field beyond a verge that the walks of many columns crossed, for every column that sees it. The
// first kMaxFieldComponents components seeded are considered. Returns the pixels adopted.
inline constexpr int kMaxFieldComponents = 16;
inline constexpr int kMinFieldSeeds = 2;  // E21: walks of two columns at least (one could be a misread verge)
int adopt_field_components(std::span<const uint8_t> candidate, std::span<const int32_t> parent,
                           std::span<const int32_t> size, int min_pixels, int min_seeds,
                           std::span<const int32_t> seeds, std::span<uint8_t> road) noexcept;

}  // namespace drivable::pipeline
