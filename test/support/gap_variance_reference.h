// Test helper: the variance of one side's gaps for one lane of an AngleBatch (smoothness_angles.h), the quantity
// whose smaller side gives s_d (Eq. 9): the mean of the first n gaps, then the mean squared deviation from it, in
// float and in that order; +inf with fewer than two gaps. The s_d kernels must reproduce it bit for bit.
#pragma once

#include <cstddef>
#include <limits>

#include "pipeline/stages/smoothness_angles.h"

namespace drivable::test {

inline float gap_variance(const pipeline::AngleBatch::Plane& gaps, std::size_t lane, int n) {
  if (n < 2) return std::numeric_limits<float>::infinity();
  float sum = 0.0f;
  for (int k = 0; k < n; ++k) sum += gaps[static_cast<std::size_t>(k)][lane];
  const float mean = sum / static_cast<float>(n);
  float acc = 0.0f;
  for (int k = 0; k < n; ++k) {
    const float d = gaps[static_cast<std::size_t>(k)][lane] - mean;
    acc += d * d;
  }
  return acc / static_cast<float>(n);
}

}  // namespace drivable::test
