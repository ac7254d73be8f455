#include "pipeline/stages/road_labelling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace drivable::pipeline {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kDegToRad = kPi / 180.0f;
// Beams that point down by less than this never meet the ground within a useful distance.
constexpr float kMinDepressionDeg = 0.2f;

int find_root(std::span<int32_t> parent, int32_t i) noexcept {
  while (parent[static_cast<std::size_t>(i)] != i) {
    const auto ui = static_cast<std::size_t>(i);
    parent[ui] = parent[static_cast<std::size_t>(parent[ui])];  // path halving
    i = parent[ui];
  }
  return i;
}

void unite(std::span<int32_t> parent, int32_t a, int32_t b) noexcept {
  const int32_t ra = find_root(parent, a), rb = find_root(parent, b);
  if (ra == rb) return;
  // The smaller index becomes the root, so the result does not depend on the visiting order.
  if (ra < rb) {
    parent[static_cast<std::size_t>(rb)] = ra;
  } else {
    parent[static_cast<std::size_t>(ra)] = rb;
  }
}

}  // namespace

float flat_ground_distance(float elevation_deg, float height_m, float max_distance_m) noexcept {
  if (elevation_deg > -kMinDepressionDeg || height_m <= 0.0f) return max_distance_m;
  return std::min(max_distance_m, height_m / std::tan(-elevation_deg * kDegToRad));
}

void distance_thresholds(std::span<const float> row_elevation_deg, int cols, float height_m, float tilt_deg,
                         float factor, float max_distance_m, std::span<float> s_dth) noexcept {
  const float step_rad = 2.0f * kPi / static_cast<float>(std::max(cols, 1));
  for (std::size_t r = 0; r < row_elevation_deg.size(); ++r) {
    const float e = row_elevation_deg[r];
    const float d = std::max(flat_ground_distance(e - tilt_deg, height_m, max_distance_m),
                             flat_ground_distance(e + tilt_deg, height_m, max_distance_m));
    s_dth[r] = factor * d * step_rad;
  }
}

void neighbour_strides(std::span<const float> row_elevation_deg, int cols, float height_m, float tilt_deg,
                       float min_spacing_m, float max_distance_m, std::span<int32_t> stride) noexcept {
  const float step_rad = 2.0f * kPi / static_cast<float>(std::max(cols, 1));
  for (std::size_t r = 0; r < row_elevation_deg.size(); ++r) {
    const float e = row_elevation_deg[r];
    // The nearer side of a tilted sensor has the smaller spacing.
    const float d = std::min(flat_ground_distance(e - tilt_deg, height_m, max_distance_m),
                             flat_ground_distance(e + tilt_deg, height_m, max_distance_m));
    const float spacing = d * step_rad;
    int s = 1;
    if (spacing > 0.0f && spacing < min_spacing_m) {
      s = static_cast<int>(std::ceil(min_spacing_m / spacing));
    } else if (!(spacing > 0.0f)) {
      s = kMaxNeighbourStride;
    }
    stride[r] = std::clamp(s, 1, kMaxNeighbourStride);
  }
}

float blind_radius(float lowest_elevation_deg, float height_m, float margin_m, float max_distance_m) noexcept {
  return flat_ground_distance(lowest_elevation_deg, height_m, max_distance_m) + margin_m;
}

int keep_large_components(std::span<const uint8_t> candidate, const PointsView& points, float max_step_m, int rows,
                          int cols, int min_pixels, const ComponentAnchor& anchor, std::span<int32_t> parent,
                          std::span<int32_t> size, std::span<uint8_t> road) noexcept {
  const std::span<const float> z = points.z;
  const auto linked = [&](int32_t a, int32_t b) noexcept {
    return candidate[static_cast<std::size_t>(b)] &&
           std::fabs(z[static_cast<std::size_t>(a)] - z[static_cast<std::size_t>(b)]) <= max_step_m;
  };
  const std::size_t n = candidate.size();
  for (std::size_t i = 0; i < n; ++i) parent[i] = static_cast<int32_t>(i);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const int32_t i = r * cols + c;
      if (!candidate[static_cast<std::size_t>(i)]) continue;
      const int32_t right = r * cols + (c + 1 == cols ? 0 : c + 1);
      if (linked(i, right)) unite(parent, i, right);
      if (r + 1 < rows && linked(i, i + cols)) unite(parent, i, i + cols);
    }
  }
  // size[root] counts the pixels; the anchored flags ride in high bits.
  constexpr int32_t kAnchored = 1 << 30, kAhead = 1 << 29, kCount = kAhead - 1;
  std::fill(size.begin(), size.end(), 0);
  const float r2 = anchor.radius_m * anchor.radius_m;
  for (std::size_t i = 0; i < n; ++i) {
    if (!candidate[i]) continue;
    int32_t& s = size[static_cast<std::size_t>(find_root(parent, static_cast<int32_t>(i)))];
    ++s;
    const float x = points.x[i], y = points.y[i], ax = std::fabs(x);
    if (x * x + y * y > r2) continue;
    if (std::fabs(z[i]) <= anchor.band_m) s |= kAnchored;
    if (std::fabs(y) <= anchor.corridor_half_width_m && std::fabs(z[i]) <= anchor.band_m + anchor.corridor_grade * ax)
      s |= kAhead;
  }
  // The strongest anchor any large component has decides which components are kept.
  int32_t required = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t s = size[i];
    if ((s & kCount) < min_pixels) continue;
    if (s & kAhead) {
      required = kAhead;
      break;
    }
    if (s & kAnchored) required = kAnchored;
  }
  int kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool keep = false;
    if (candidate[i]) {
      const int32_t s = size[static_cast<std::size_t>(find_root(parent, static_cast<int32_t>(i)))];
      keep = (s & kCount) >= min_pixels && (s & required) == required;
    }
    road[i] = keep ? 1 : 0;
    kept += keep ? 1 : 0;
  }
  return kept;
}

namespace {

// E12: q goes on from p at a drivable grade with no step or obstacle cell on the line between them.
bool continues_grade(const RoadGradeWalk& w, float px, float py, float pz, float qx, float qy, float qz) noexcept {
  if (std::abs(qy) > w.corridor_half_width_m) return false;
  const float d = std::hypot(qx - px, qy - py);
  if (std::abs(qz - pz) > std::max(kMaxLinkStepM, w.max_grade * d)) return false;
  const int n = static_cast<int>(std::ceil(d / (0.5f * w.grid.cell_m)));
  for (int k = 1; k <= n; ++k) {
    const float u = static_cast<float>(k) / static_cast<float>(n);
    const int cell = w.grid.cell_of(px + u * (qx - px), py + u * (qy - py));
    if (cell < 0) return false;
    const auto ci = static_cast<std::size_t>(cell);
    if (w.step_cell[ci] || w.obstacle_cell[ci]) return false;
  }
  return true;
}

}  // namespace

void road_area(const PointsView& points, std::span<const uint8_t> road, int rows, int cols, const PolarLut& lut,
               float blind_radius_m, std::span<float> scratch, std::span<uint8_t> area,
               std::span<const uint8_t> point_label, const RoadGradeWalk* grade) noexcept {
  const auto bins_u = static_cast<std::size_t>(lut.bins);
  const std::span<float> boundary = scratch.first(bins_u);
  const std::span<float> blind = scratch.subspan(bins_u, bins_u);
  std::fill(boundary.begin(), boundary.end(), 0.0f);
  std::fill(blind.begin(), blind.end(), blind_radius_m);
  for (int c = 0; c < cols; ++c) {
    float reach2 = 0.0f;
    std::size_t far = 0;
    bool first = true;
    int skipped = 0;
    float last_x = 0.0f, last_y = 0.0f, last_z = 0.0f;
    for (int r = 0; r < rows; ++r) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(c);
      if (!(points.range_m[i] > 0.0f)) continue;
      if (first) {
        first = false;
        const auto b = static_cast<std::size_t>(azimuth_bin(points.y[i], points.x[i], lut.bins));
        blind[b] = std::min(blind[b], std::hypot(points.x[i], points.y[i]));
      }
      if (!road[i] && grade != nullptr && reach2 > 0.0f && !point_label.empty() &&
          point_label[i] == static_cast<uint8_t>(PointLabel::kGround) &&
          continues_grade(*grade, last_x, last_y, last_z, points.x[i], points.y[i], points.z[i])) {
        skipped = 0;
      } else if (!road[i]) {
        if (skipped < kRoadWalkSkip && reach2 > 0.0f && !point_label.empty() &&
            point_label[i] == static_cast<uint8_t>(PointLabel::kGround) &&
            std::abs(points.z[i] - last_z) <= kMaxLinkStepM) {
          ++skipped;
          continue;
        }
        break;
      }
      if (skipped > 0 && std::abs(points.z[i] - last_z) > kMaxLinkStepM) break;
      skipped = 0;
      last_x = points.x[i], last_y = points.y[i], last_z = points.z[i];
      const float d2 = points.x[i] * points.x[i] + points.y[i] * points.y[i];
      if (d2 > reach2) {
        reach2 = d2;
        far = i;
      }
    }
    if (reach2 <= 0.0f) continue;
    const auto b = static_cast<std::size_t>(azimuth_bin(points.y[far], points.x[far], lut.bins));
    boundary[b] = std::max(boundary[b], std::sqrt(reach2));
  }
  // "Connected end to end": a short run of empty bins takes the nearer of the two bins that enclose it.
  const int bins = lut.bins;
  for (int b = 0; b < bins; ++b) {
    if (boundary[static_cast<std::size_t>(b)] > 0.0f) continue;
    int prev = 1, next = 1;
    while (prev <= kRoadGapBins && boundary[static_cast<std::size_t>((b - prev + bins) % bins)] == 0.0f) ++prev;
    while (next <= kRoadGapBins && boundary[static_cast<std::size_t>((b + next) % bins)] == 0.0f) ++next;
    if (prev + next - 1 <= kRoadGapBins) {
      // Reads only bins that were non-empty before this pass started at b (prev side may be a bridged bin: it is
      // never larger than the original ends, so the result does not grow across passes).
      boundary[static_cast<std::size_t>(b)] = std::min(boundary[static_cast<std::size_t>((b - prev + bins) % bins)],
                                                       boundary[static_cast<std::size_t>((b + next) % bins)]);
    }
  }
  const std::size_t cells = area.size();
  for (std::size_t c = 0; c < cells; ++c) {
    const float d = lut.distance_m[c];
    area[c] = (d <= blind[lut.bin[c]] || d <= boundary[lut.bin[c]]) ? 1 : 0;
  }
}

}  // namespace drivable::pipeline
