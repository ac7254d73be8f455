// Test helper: range images with random points for the deskew tests (and any kernel test that needs points with
// holes). Every pixel draws x, y (uniform in [-40, 40) m), z (a tenth of such a draw) and a share s in [0, 1) from
// std::mt19937(seed), in that order, so the same seed gives the same image on every platform's libstdc++; the test
// says which pixels have a return and when they fired.
#pragma once

#include <cstdint>
#include <random>

#include "drivers/common/scan.h"

namespace drivable::test {

// `range(col, s)`: range_m of a pixel of column `col` (0 or NaN for no return); `time(col, i)`: its time_offset_ns,
// i the pixel's index over all layers.
template <class Range, class Time>
drivers::RangeImage random_range_image(int rows, int cols, int layers, unsigned seed, Range range, Time time) {
  drivers::RangeImage im;
  im.allocate(rows, cols, layers);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-40.0f, 40.0f), share(0.0f, 1.0f);
  for (std::size_t i = 0; i < im.range_m.size(); ++i) {
    const auto col = static_cast<int>(i % static_cast<std::size_t>(cols));
    im.x[i] = u(rng), im.y[i] = u(rng), im.z[i] = 0.1f * u(rng);
    im.range_m[i] = range(col, share(rng));
    im.time_offset_ns[i] = time(col, i);
  }
  return im;
}

}  // namespace drivable::test
