// Order and time continuity of a decoder's accepted data packets, for families whose packets carry a first
// block azimuth (whole 0.01 degrees) and a sensor time. Per packet: no allocation, no exceptions.
#pragma once

#include <cstdint>

#include "drivers/common/decoder.h"

namespace drivable::drivers {

class PacketOrder {
 public:
  // kDuplicate: same first azimuth and sensor time as the last accepted packet. kOutOfOrder: first azimuth more
  // than 180 degrees behind it, until kResyncAfter such packets in a row (then the stream restarted: follow it).
  // Both leave the state as it was. kNone accepts the packet and counts, when `sensor_time_ok`, a time that did
  // not advance in `counters.time_stalls` and one going backwards or more than 1 s ahead in `counters.time_jumps`.
  [[nodiscard]] PacketError accept(int first_azimuth_centi, int64_t sensor_ns, bool sensor_time_ok,
                                   DecodeCounters& counters) noexcept {
    if (have_previous_) {
      if (first_azimuth_centi == previous_azimuth_ && sensor_ns == previous_sensor_ns_) return PacketError::kDuplicate;
      const int step = (first_azimuth_centi - previous_azimuth_ + 36000) % 36000;
      if (step > 18000 && ++out_of_order_run_ < kResyncAfter) return PacketError::kOutOfOrder;
    }
    out_of_order_run_ = 0;
    if (sensor_time_ok && have_previous_) {
      const int64_t dt = sensor_ns - previous_sensor_ns_;
      if (dt == 0)
        ++counters.time_stalls;
      else if (dt < 0 || dt > 1'000'000'000)
        ++counters.time_jumps;
    }
    have_previous_ = true;
    previous_azimuth_ = first_azimuth_centi;
    if (sensor_time_ok) previous_sensor_ns_ = sensor_ns;
    return PacketError::kNone;
  }

  static constexpr int kResyncAfter = 8;

 private:
  bool have_previous_ = false;
  int previous_azimuth_ = 0;  // 0.01 deg, first block of the last accepted packet
  int64_t previous_sensor_ns_ = 0;
  int out_of_order_run_ = 0;
};

}  // namespace drivable::drivers
