#include "drivers/robosense/robosense_packet.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "drivers/common/civil_time.h"

namespace drivable::drivers {
namespace {

constexpr int64_t kNsPerSecond = 1'000'000'000;
// Past this (year 2255) the ns count would not fit int64_t; a 48-bit seconds field can say far more.
constexpr int64_t kMaxSeconds = 9'000'000'000;
constexpr int kDifopTailOffset = 1246;  // `0F F0` (§3.1)

uint64_t read_be(const uint8_t* p, int bytes) noexcept {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

void put_be(uint8_t* p, int bytes, uint64_t v) noexcept {
  for (int i = bytes - 1; i >= 0; --i) {
    p[i] = static_cast<uint8_t>(v);
    v >>= 8;
  }
}

// One 3-byte DIFOP angle record in degrees; false when the record is unprogrammed (sign byte 0xFF, §3.1).
bool read_angle(RsAngleFormat format, const uint8_t* p, int laser, float& deg) noexcept {
  switch (format) {
    case RsAngleFormat::kRs16Pitch: {
      const uint32_t raw = static_cast<uint32_t>(read_be(p, 3));
      if (raw == 0xFFFFFFu) return false;
      const float magnitude = static_cast<float>(raw) * 1e-4f;
      deg = laser < 8 ? -magnitude : magnitude;  // channels 1-8 point down (§3.2)
      return true;
    }
    case RsAngleFormat::kSignMilli:
    case RsAngleFormat::kSignCenti: {
      if (p[0] == 0xFF) return false;
      const float scale = format == RsAngleFormat::kSignMilli ? 1e-3f : 1e-2f;
      const float magnitude = static_cast<float>(rs_be16(p + 1)) * scale;
      deg = p[0] != 0 ? -magnitude : magnitude;  // any non-zero sign is negative, as rs_driver
      return true;
    }
  }
  return false;
}

void write_angle(RsAngleFormat format, float deg, uint8_t* p) noexcept {
  switch (format) {
    case RsAngleFormat::kRs16Pitch: put_be(p, 3, static_cast<uint64_t>(std::lround(std::fabs(deg) * 1e4f))); return;
    case RsAngleFormat::kSignMilli:
    case RsAngleFormat::kSignCenti: {
      const float scale = format == RsAngleFormat::kSignMilli ? 1e3f : 1e2f;
      p[0] = deg < 0.0f ? 0x01 : 0x00;
      rs_put_be16(p + 1, static_cast<uint32_t>(std::min(65535L, std::lround(std::fabs(deg) * scale))));
      return;
    }
  }
}

}  // namespace

bool rs_header_time(const RsLayout& layout, const uint8_t* payload, int64_t& time_ns) noexcept {
  const uint8_t* p = payload + layout.time_offset;
  if (layout.time_format == RsTimeFormat::kSecondsMicros) {
    const auto seconds = static_cast<int64_t>(read_be(p, 6));
    const auto micros = static_cast<int64_t>(read_be(p + 6, 4));
    if (micros >= 1'000'000 || seconds > kMaxSeconds) return false;
    time_ns = seconds * kNsPerSecond + micros * 1000;
    return true;
  }
  // Calendar form: the six civil bytes, then milliseconds and microseconds (big-endian u16 each).
  const int ms = rs_be16(p + 6), us = rs_be16(p + 8);
  int64_t seconds = 0;
  if (ms > 999 || us > 999 || !civil_bytes_to_seconds(p, seconds)) return false;
  time_ns = seconds * kNsPerSecond + int64_t{ms} * 1'000'000 + int64_t{us} * 1000;
  return true;
}

void rs_write_header_time(const RsLayout& layout, int64_t time_ns, uint8_t* payload) noexcept {
  uint8_t* p = payload + layout.time_offset;
  const int64_t seconds = time_ns / kNsPerSecond;
  const int64_t sub_ns = time_ns % kNsPerSecond;
  if (layout.time_format == RsTimeFormat::kSecondsMicros) {
    put_be(p, 6, static_cast<uint64_t>(seconds));
    put_be(p + 6, 4, static_cast<uint64_t>(sub_ns / 1000));
    return;
  }
  seconds_to_civil_bytes(seconds, p);
  rs_put_be16(p + 6, static_cast<uint32_t>(sub_ns / 1'000'000));
  rs_put_be16(p + 8, static_cast<uint32_t>((sub_ns / 1000) % 1000));
}

PacketError parse_robosense_difop(const RsLayout& layout, int lasers, std::span<const uint8_t> payload,
                                  RsDifop& out) noexcept {
  if (payload.size() < static_cast<std::size_t>(kRsPacketBytes)) return PacketError::kTruncated;
  if (!std::equal(kRsDifopId.begin(), kRsDifopId.end(), payload.begin())) return PacketError::kBadMagic;
  if (payload.size() > static_cast<std::size_t>(kRsPacketBytes)) return PacketError::kWrongModel;
  const uint8_t* p = payload.data();
  out.rpm = rs_be16(p + kRsDifopRpmOffset);
  out.return_mode_code = p[kRsDifopReturnModeOffset];
  out.reversed = layout.difop_reversal_byte >= 0 && p[layout.difop_reversal_byte] != 0;
  out.angles_valid = true;
  const int n = std::min(lasers, kMaxLasers);
  for (int k = 0; k < n && out.angles_valid; ++k) {
    const auto i = static_cast<std::size_t>(k);
    float elevation = 0.0f;
    float azimuth = 0.0f;
    bool ok = read_angle(layout.angle_format, p + layout.vertical_offset + 3 * k, k, elevation);
    if (ok && layout.horizontal_offset >= 0) {
      ok = read_angle(layout.angle_format, p + layout.horizontal_offset + 3 * k, k, azimuth);
    }
    // rs_driver rejects angles outside [-90, 180) degrees (§3.1).
    ok = ok && elevation >= -90.0f && elevation < 180.0f && azimuth >= -90.0f && azimuth < 180.0f;
    out.elevation_deg[i] = elevation;
    out.azimuth_offset_deg[i] = azimuth;
    out.angles_valid = ok;
  }
  return PacketError::kNone;
}

std::array<uint8_t, kRsPacketBytes> make_robosense_difop(const RsLayout& layout, const Calibration& calibration,
                                                         uint16_t rpm, uint8_t return_mode_code) {
  std::array<uint8_t, kRsPacketBytes> p{};
  std::copy(kRsDifopId.begin(), kRsDifopId.end(), p.begin());
  rs_put_be16(p.data() + kRsDifopRpmOffset, rpm);
  rs_put_be16(p.data() + 32, 0);      // FOV start, 0.01 deg
  rs_put_be16(p.data() + 34, 36000);  // FOV end
  p[kRsDifopReturnModeOffset] = return_mode_code;
  for (int k = 0; k < calibration.lasers && k < kMaxLasers; ++k) {
    const LaserCalibration& laser = calibration.laser[static_cast<std::size_t>(k)];
    write_angle(layout.angle_format, laser.elevation_deg, p.data() + layout.vertical_offset + 3 * k);
    if (layout.horizontal_offset >= 0) {
      write_angle(layout.angle_format, laser.azimuth_offset_deg, p.data() + layout.horizontal_offset + 3 * k);
    }
  }
  p[kDifopTailOffset] = 0x0F;
  p[kDifopTailOffset + 1] = 0xF0;
  return p;
}

ReturnMode rs_return_mode(const RsLayout& layout, uint8_t code) noexcept {
  if (code == layout.mode_dual) return ReturnMode::kDual;
  if (code == layout.mode_strongest) return ReturnMode::kStrongest;
  if (code == layout.mode_last) return ReturnMode::kLast;
  return ReturnMode::kUnknown;
}

}  // namespace drivable::drivers
