// Why drivable cells are missed (drivable-eval --misses): every cell the truth calls drivable and the output does
// not, counted by what the pipeline's layers said there (road area M2, reachable area M3, obstacle or step cell, no
// return in the cell), every cell called drivable against the truth by the truth's class, and the IoU each layer
// alone would have scored.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "pipeline/stages/stage.h"
#include "tools/simcore/truth.h"

namespace drivable::tools {

class MissBreakdown {
 public:
  void add(const sim::TruthGrid& truth, const pipeline::Frame& predicted);
  [[nodiscard]] std::string to_text() const;

 private:
  // Index: bit 0 = M2, bit 1 = M3, bit 2 = obstacle cell, bit 3 = step cell, bit 4 = returns in the cell.
  std::array<uint64_t, 32> missed_{};
  std::array<uint64_t, 4> false_by_truth_{};  // by truth CellClass
  // What each layer alone would score as the drivable class, over cells the truth observed: M2, M3, M2 and M3,
  // M2 or M3, the output. Intersection and union with the truth's drivable cells.
  std::array<uint64_t, 5> layer_inter_{}, layer_union_{};
  uint64_t truth_drivable_ = 0;
};

}  // namespace drivable::tools
