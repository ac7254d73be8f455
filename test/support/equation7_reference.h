// Test helper: Eq. 7 (the extremum filter of ground_model.h) for one cell of a rows x cols grey-level grid, in
// float with the operations in the order ground_model.h states: the positive neighbours (i, j + a) then (i + a, j)
// for a = -far, -near, near, far; a centre strictly between their minimum and maximum (or with fewer than two of
// them) stays; equal neighbours give their value; else the mean, the weights (|v - mean| + 1e-3)^-2 and the
// weighted mean. The vector kernels must reproduce it bit for bit.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace drivable::test {

inline float equation7(const std::vector<float>& src, int rows, int cols, int r, int c, int near, int far) {
  const auto at = [&](int rr, int cc) { return src[static_cast<std::size_t>(rr * cols + cc)]; };
  const float centre = at(r, c);
  if (centre <= 0.0f) return centre;
  std::vector<float> v;
  for (int a : {-far, -near, near, far}) {
    if (c + a >= 0 && c + a < cols && at(r, c + a) > 0.0f) v.push_back(at(r, c + a));
    if (r + a >= 0 && r + a < rows && at(r + a, c) > 0.0f) v.push_back(at(r + a, c));
  }
  if (v.size() < 2) return centre;
  const float lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
  if (centre < hi && centre > lo) return centre;
  if (hi == lo) return lo;
  float sum = 0.0f;
  for (float x : v) sum += x;
  const float mean = sum / static_cast<float>(v.size());
  float wsum = 0.0f, acc = 0.0f;
  for (float x : v) {
    const float d = std::fabs(x - mean) + 1e-3f;
    const float w = 1.0f / (d * d);
    wsum += w;
    acc += w * x;
  }
  return acc / wsum;
}

}  // namespace drivable::test
