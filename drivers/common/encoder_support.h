// Pieces every vendor PacketEncoder needs the same way: the spin seen from consecutive groups (for the rpm a
// DIFOP reports and the azimuth step used to pad a last packet) and appending a finished packet. Not hot path.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "drivers/common/encoder.h"

namespace drivable::drivers {

// Azimuths in whole 0.01 degrees [0, 36000), times in ns.
struct GroupSpin {
  bool have_group = false;
  int last_azimuth_centi = 0;  // the newest group's; an encoder padding a packet may move it on
  int64_t last_time_ns = 0;
  int step_centi = 0;  // between the last two groups (0 until two were seen)
  double rpm = 600.0;  // from that step and its time, while both are positive

  // Records a group; returns its azimuth in 0.01 degrees.
  int observe(float azimuth_deg, int64_t time_ns) noexcept;
};

void append_packet(std::span<const uint8_t> payload, int64_t time_ns, uint16_t port,
                   std::vector<EncodedPacket>& out);

}  // namespace drivable::drivers
