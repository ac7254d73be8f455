#include "tools/eval/miss_breakdown.h"

#include <fmt/core.h>

namespace drivable::tools {

void MissBreakdown::add(const sim::TruthGrid& truth, const pipeline::Frame& predicted) {
  const auto& b = predicted.perception;
  const std::size_t n = std::min(truth.cls.size(), predicted.grid.cls.size());
  constexpr auto kDrivable = static_cast<uint8_t>(pipeline::CellClass::kDrivable);
  for (std::size_t i = 0; i < n; ++i) {
    const bool t = truth.cls[i] == kDrivable, p = predicted.grid.cls[i] == kDrivable;
    if (t) ++truth_drivable_;
    if (truth.cls[i] != static_cast<uint8_t>(pipeline::CellClass::kUnknown)) {
      const bool m2 = b.road_area[i] != 0, m3 = b.reachable[i] != 0;
      const std::array<bool, 5> layer{m2, m3, m2 && m3, m2 || m3, p};
      for (std::size_t k = 0; k < layer.size(); ++k) {
        layer_inter_[k] += (t && layer[k]) ? 1 : 0;
        layer_union_[k] += (t || layer[k]) ? 1 : 0;
      }
    }
    if (t && !p) {
      const unsigned key = (b.road_area[i] ? 1u : 0u) | (b.reachable[i] ? 2u : 0u) | (b.obstacle_cell[i] ? 4u : 0u) |
                           (b.step_cell[i] ? 8u : 0u) | (b.cell_points[i] != 0 ? 16u : 0u);
      ++missed_[key];
    } else if (p && !t && truth.cls[i] < false_by_truth_.size()) {
      ++false_by_truth_[truth.cls[i]];
    }
  }
}

std::string MissBreakdown::to_text() const {
  uint64_t missed = 0;
  for (const uint64_t m : missed_) missed += m;
  std::string s = fmt::format("drivable cells missed: {} of {} truth drivable\n", missed, truth_drivable_);
  const auto pct = [](uint64_t a, uint64_t b) { return b == 0 ? 0.0 : 100.0 * static_cast<double>(a) / static_cast<double>(b); };
  for (unsigned k = 0; k < missed_.size(); ++k) {
    if (missed_[k] == 0) continue;
    s += fmt::format("  {:6.2f} %  M2={} M3={} obstacle={} step={} returns={}\n", pct(missed_[k], truth_drivable_),
                     k & 1u, (k >> 1) & 1u, (k >> 2) & 1u, (k >> 3) & 1u, (k >> 4) & 1u);
  }
  s += fmt::format("drivable predicted against truth: unknown {} obstacle {} ground-not-drivable {}\n",
                   false_by_truth_[0], false_by_truth_[2], false_by_truth_[3]);
  static constexpr std::array<const char*, 5> kLayerNames{"M2", "M3", "M2 and M3", "M2 or M3", "output"};
  s += "drivable IoU of each layer alone (observed cells):";
  for (std::size_t k = 0; k < kLayerNames.size(); ++k)
    s += fmt::format(" {} {:.2f} %{}", kLayerNames[k], pct(layer_inter_[k], layer_union_[k]), k + 1 < kLayerNames.size() ? "," : "\n");
  return s;
}

}  // namespace drivable::tools
