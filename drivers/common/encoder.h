// The inverse of a decoder: builds the real packet encoding of a model from the returns of each firing group.
// Used by the drivers' round-trip tests, the fuzz corpora and the scene simulator (tools/sim). Not hot path.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

struct EncodedPacket {
  std::vector<uint8_t> payload;
  int64_t time_ns = 0;     // time of the packet's first group (for the pcap record)
  uint16_t port = 0;       // destination UDP port (data or aux)
};

// What the sensor measured in one firing group; arrays indexed by laser id, range 0 = no return.
struct GroupReturns {
  float azimuth_deg = 0.0f;  // the group's raw azimuth [0, 360)
  int64_t time_ns = 0;       // the group's time
  std::span<const float> range_m;
  std::span<const uint8_t> intensity;
  std::span<const float> second_range_m;      // dual return mode only; empty otherwise
  std::span<const uint8_t> second_intensity;  // dual return mode only
};

class PacketEncoder {
 public:
  virtual ~PacketEncoder() = default;
  // Appends one group; when a packet is full it is appended to `out`.
  virtual void add_group(const GroupReturns& group, std::vector<EncodedPacket>& out) = 0;
  // Emits the partly filled packet, if any (padding as the sensor would).
  virtual void finish(std::vector<EncodedPacket>& out) = 0;
  // The aux packets the sensor sends (position packet / DIFOP with the calibration), if the model has any.
  virtual void aux_packets(int64_t time_ns, std::vector<EncodedPacket>& out) = 0;
};

}  // namespace drivable::drivers
