#include "drivers/common/encoder_support.h"

#include <cmath>
#include <utility>

namespace drivable::drivers {

int GroupSpin::observe(float azimuth_deg, int64_t time_ns) noexcept {
  const int azimuth = static_cast<int>(std::lround(azimuth_deg * 100.0f)) % 36000;
  if (have_group) {
    step_centi = (azimuth - last_azimuth_centi + 36000) % 36000;
    const double dt_us = static_cast<double>(time_ns - last_time_ns) * 1e-3;
    if (step_centi > 0 && dt_us > 0.0) rpm = step_centi / 36000.0 / dt_us * 60e6;
  }
  have_group = true;
  last_azimuth_centi = azimuth;
  last_time_ns = time_ns;
  return azimuth;
}

void append_packet(std::span<const uint8_t> payload, int64_t time_ns, uint16_t port,
                   std::vector<EncodedPacket>& out) {
  EncodedPacket packet;
  packet.payload.assign(payload.begin(), payload.end());
  packet.time_ns = time_ns;
  packet.port = port;
  out.push_back(std::move(packet));
}

}  // namespace drivable::drivers
