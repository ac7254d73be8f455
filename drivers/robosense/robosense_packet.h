// Byte-level reading and writing of RoboSense MSOP headers and DIFOP packets (all multi-byte fields big-endian,
// spec §3.1). Decoding functions are noexcept and allocation-free; the writers serve the encoder and tests.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "drivers/common/decoder.h"
#include "drivers/common/sensor_model.h"
#include "drivers/robosense/robosense_layout.h"

namespace drivable::drivers {

[[nodiscard]] inline uint16_t rs_be16(const uint8_t* p) noexcept {
  return static_cast<uint16_t>((uint32_t{p[0]} << 8) | p[1]);
}
inline void rs_put_be16(uint8_t* p, uint32_t v) noexcept {
  p[0] = static_cast<uint8_t>(v >> 8);
  p[1] = static_cast<uint8_t>(v);
}

// The MSOP header time in ns since the epoch, UTC (calendar form read as UTC, §7 item 13). Returns false when the
// fields are impossible (month 0, 61 seconds, 1000 ms, ...), leaving `time_ns` unchanged.
[[nodiscard]] bool rs_header_time(const RsLayout& layout, const uint8_t* payload, int64_t& time_ns) noexcept;
void rs_write_header_time(const RsLayout& layout, int64_t time_ns, uint8_t* payload) noexcept;

// What a DIFOP packet tells a decoder.
struct RsDifop {
  bool angles_valid = false;  // false: unprogrammed (sign 0xFF) or out-of-range angles; keep the old table
  std::array<float, kMaxLasers> elevation_deg{};
  std::array<float, kMaxLasers> azimuth_offset_deg{};
  uint16_t rpm = 0;
  uint8_t return_mode_code = 0;
  bool reversed = false;  // Bpearl rotation-direction byte set: azimuth mirrored (§3.6)
};

// kNone, kTruncated (short), kBadMagic (id) or kWrongModel (longer than a DIFOP).
[[nodiscard]] PacketError parse_robosense_difop(const RsLayout& layout, int lasers, std::span<const uint8_t> payload,
                                                RsDifop& out) noexcept;
// A 1248-byte DIFOP carrying `calibration`'s angles in the layout's format, `rpm` and the return-mode code.
std::array<uint8_t, kRsPacketBytes> make_robosense_difop(const RsLayout& layout, const Calibration& calibration,
                                                         uint16_t rpm, uint8_t return_mode_code);

[[nodiscard]] ReturnMode rs_return_mode(const RsLayout& layout, uint8_t code) noexcept;

}  // namespace drivable::drivers
