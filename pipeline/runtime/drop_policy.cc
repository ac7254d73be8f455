#include "pipeline/runtime/drop_policy.h"

namespace drivable::pipeline::runtime {

std::size_t select_scans(DropPolicy policy, std::span<const uint32_t> sensor_of, std::span<bool> keep) noexcept {
  const std::size_t n = sensor_of.size() < keep.size() ? sensor_of.size() : keep.size();
  std::size_t dropped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bool newer_exists = false;
    if (policy == DropPolicy::kDropOldest) {
      for (std::size_t j = i + 1; j < n && !newer_exists; ++j) newer_exists = sensor_of[j] == sensor_of[i];
    }
    keep[i] = !newer_exists;
    dropped += newer_exists ? 1 : 0;
  }
  return dropped;
}

}  // namespace drivable::pipeline::runtime
