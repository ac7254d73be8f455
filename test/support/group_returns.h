// Test helper: one firing group as PacketEncoder::add_group takes it, for the tests, benchmarks and corpus
// builders that encode made-up returns (arrays by laser id, range 0 = no return).
#pragma once

#include <cstdint>
#include <span>

#include "drivers/common/encoder.h"

namespace drivable::test {

// A return lane of a group: range (metres) and intensity per laser id.
struct ReturnLane {
  std::span<const float> range_m;
  std::span<const uint8_t> intensity;
};

// The group at `azimuth_deg` / `time_ns` with `first` as its (only or first) return; `second` goes in only when
// `dual`, so a single-return encoder sees empty second lanes.
inline drivers::GroupReturns group_returns(float azimuth_deg, int64_t time_ns, ReturnLane first, ReturnLane second,
                                           bool dual) {
  drivers::GroupReturns gr;
  gr.azimuth_deg = azimuth_deg;
  gr.time_ns = time_ns;
  gr.range_m = first.range_m;
  gr.intensity = first.intensity;
  if (dual) {
    gr.second_range_m = second.range_m;
    gr.second_intensity = second.intensity;
  }
  return gr;
}

}  // namespace drivable::test
