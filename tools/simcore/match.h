// Matches decoded range-image pixels to the simulator's truth points: same laser, nearest azimuth within a
// tolerance, range within a tolerance. Keyed this way (not by column) so the match does not depend on how the
// assembler bins columns or where it cuts rotations; scans are paired with simulated frames by time.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "drivers/common/scan.h"
#include "drivers/common/sensor_model.h"
#include "tools/simcore/truth.h"

namespace drivable::sim {

class TruthIndex {
 public:
  void build(const std::vector<TruthPoint>& points) {
    points_ = &points;
    for (auto& v : by_laser_) v.clear();
    for (std::size_t i = 0; i < points.size(); ++i) {
      const TruthPoint& p = points[i];
      if (p.laser < drivers::kMaxLasers) by_laser_[p.laser].emplace_back(p.azimuth_deg, static_cast<uint32_t>(i));
    }
    for (auto& v : by_laser_) std::sort(v.begin(), v.end());
  }

  // Index of the truth point of `laser` nearest to `azimuth_deg` (wrap-aware) within `tol_deg` whose range is
  // within `range_tol_m` of `range_m`; -1 when there is none.
  [[nodiscard]] int find(int laser, float azimuth_deg, float range_m, float tol_deg, float range_tol_m) const {
    if (laser < 0 || laser >= drivers::kMaxLasers || points_ == nullptr) return -1;
    const auto& v = by_laser_[static_cast<std::size_t>(laser)];
    if (v.empty()) return -1;
    int best = -1;
    float best_d = tol_deg;
    auto consider = [&](std::size_t k) {
      float d = std::abs(v[k].first - azimuth_deg);
      d = std::min(d, 360.0f - d);
      const TruthPoint& p = (*points_)[v[k].second];
      if (d <= best_d && std::abs(p.range_m - range_m) <= range_tol_m) {
        best_d = d;
        best = static_cast<int>(v[k].second);
      }
    };
    auto scan_from = [&](float az) {
      auto it = std::lower_bound(v.begin(), v.end(), std::make_pair(az - tol_deg, uint32_t{0}));
      for (; it != v.end() && it->first <= az + tol_deg; ++it) consider(static_cast<std::size_t>(it - v.begin()));
    };
    scan_from(azimuth_deg);
    if (azimuth_deg < tol_deg) scan_from(azimuth_deg + 360.0f);
    if (azimuth_deg > 360.0f - tol_deg) scan_from(azimuth_deg - 360.0f);
    return best;
  }

 private:
  const std::vector<TruthPoint>* points_ = nullptr;
  std::array<std::vector<std::pair<float, uint32_t>>, drivers::kMaxLasers> by_laser_;
};

// The simulated frame a decoded scan belongs to: the one whose time span holds the scan's middle; -1 if none.
// `frame_start_ns` holds each frame's start (poses.csv); the last frame is as long as the one before it.
inline int frame_of_scan(const drivers::Scan& scan, const std::vector<int64_t>& frame_start_ns) {
  if (frame_start_ns.empty()) return -1;
  const int64_t mid = scan.start_time_ns / 2 + scan.end_time_ns / 2;
  const int64_t span = frame_start_ns.size() > 1 ? frame_start_ns[1] - frame_start_ns[0] : 100'000'000;
  for (std::size_t f = 0; f < frame_start_ns.size(); ++f) {
    const int64_t end = f + 1 < frame_start_ns.size() ? frame_start_ns[f + 1] : frame_start_ns[f] + span;
    if (mid >= frame_start_ns[f] && mid < end) return static_cast<int>(f);
  }
  return -1;
}

struct MatchStats {
  uint64_t matched = 0, unmatched = 0;
  double sum_abs_range_error_m = 0.0;
};

// For every pixel of layer 0 with a return: the truth label (PointLabel) or kNone when unmatched, written to
// `labels` (index = row * cols + col).
inline MatchStats label_pixels(const drivers::RangeImage& im, const TruthIndex& index,
                               const std::vector<TruthPoint>& truth, double distance_unit_m,
                               std::vector<uint8_t>& labels) {
  MatchStats st;
  const auto n = static_cast<std::size_t>(im.rows) * static_cast<std::size_t>(im.cols);
  labels.assign(n, static_cast<uint8_t>(PointLabel::kNone));
  const float tol_deg = 1.5f * 360.0f / static_cast<float>(std::max(1, im.cols));
  const float range_tol = static_cast<float>(0.02 + 2.0 * distance_unit_m);
  for (int r = 0; r < im.rows; ++r) {
    const int laser = im.row_laser[static_cast<std::size_t>(r)];
    for (int c = 0; c < im.cols; ++c) {
      const auto i = static_cast<std::size_t>(im.index(0, r, c));
      if (!(im.range_m[i] > 0.0f)) continue;
      const int k = index.find(laser, im.azimuth_deg[i], im.range_m[i], tol_deg, range_tol);
      if (k < 0) {
        ++st.unmatched;
        continue;
      }
      ++st.matched;
      st.sum_abs_range_error_m += std::abs(truth[static_cast<std::size_t>(k)].range_m - im.range_m[i]);
      labels[static_cast<std::size_t>(r) * static_cast<std::size_t>(im.cols) + static_cast<std::size_t>(c)] =
          truth[static_cast<std::size_t>(k)].label;
    }
  }
  return st;
}

}  // namespace drivable::sim
