// Byte-level reading and writing of Leishen MSOP trailers and DIFOP packets (MSOP little-endian, DIFOP
// big-endian, spec §4.2-§4.4). Decoding functions are noexcept and allocation-free.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "drivers/common/decoder.h"
#include "drivers/common/sensor_model.h"
#include "drivers/leishen/leishen_layout.h"

namespace drivable::drivers {

[[nodiscard]] inline uint16_t ls_le16(const uint8_t* p) noexcept {
  return static_cast<uint16_t>(p[0] | (uint32_t{p[1]} << 8));
}
[[nodiscard]] inline uint32_t ls_le32(const uint8_t* p) noexcept {
  return p[0] | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) | (uint32_t{p[3]} << 24);
}
inline void ls_put_le16(uint8_t* p, uint32_t v) noexcept {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void ls_put_le32(uint8_t* p, uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}

// How the sub-second field of a V4.0 trailer counts (§4.4, §7 item 14).
enum class LsSubsecond : uint8_t { kNanoseconds, kMicroseconds };

// The time in an MSOP trailer, ns since the epoch.
// V4.0: full time (UTC date or PTP seconds + sub-second). V3.0: only microseconds within the second; the second
// is the one that puts the result nearest `reference_ns` (the DIFOP date, or the host clock).
[[nodiscard]] bool ls_trailer_time(const LsLayout& layout, const uint8_t* payload, LsSubsecond unit,
                                   int64_t reference_ns, int64_t& time_ns) noexcept;
void ls_write_trailer_time(const LsLayout& layout, int64_t time_ns, uint8_t* payload) noexcept;

struct LsDifop {
  uint16_t rpm = 0;
  bool has_date = false;  // V3.0: date/time of day @52-57
  int64_t date_seconds = 0;
  LsSubsecond subsecond = LsSubsecond::kNanoseconds;  // V4.0: time-service mode @45 (2 = NTP: microseconds)
  bool has_angles = false;                            // V3.0 vertical angles @245, in laser-id order
  std::array<float, kMaxLasers> elevation_deg{};
};

[[nodiscard]] PacketError parse_leishen_difop(const LsLayout& layout, int lasers, std::span<const uint8_t> payload,
                                              LsDifop& out) noexcept;
std::array<uint8_t, kLsDifopBytes> make_leishen_difop(const LsLayout& layout, const Calibration& calibration,
                                                      uint16_t rpm, int64_t time_ns);

}  // namespace drivable::drivers
