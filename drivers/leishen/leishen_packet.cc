#include "drivers/leishen/leishen_packet.h"

#include <algorithm>
#include <cmath>

#include "drivers/common/civil_time.h"

namespace drivable::drivers {
namespace {

constexpr int64_t kNsPerSecond = 1'000'000'000;
// Past this (year 2255) the ns count would not fit int64_t; 40-bit PTP seconds can say far more.
constexpr int64_t kMaxSeconds = 9'000'000'000;
constexpr std::array<uint8_t, 4> kDifopId = {0xA5, 0xFF, 0x00, 0x5A};  // §4.2
constexpr int kDifopRpm = 8;
constexpr int kDifopTimeService = 45;
constexpr int kDifopDate = 52;
constexpr int kDifopAngles = 245;
constexpr int kDifopVersion = 1196;   // generation bytes the vendor driver reads (§4.1)
constexpr uint8_t kPtpMarker = 0xFF;  // MSOP[1200] in PTP mode (vendor SDK, §4.4)

// C32 V3.0: DIFOP position of laser k's angle (ascending list; §4.1 table {0,16,1,17,...,15,31}).
int c32_difop_index(int laser) noexcept { return laser % 2 == 0 ? laser / 2 : 16 + laser / 2; }

}  // namespace

bool ls_trailer_time(const LsLayout& layout, const uint8_t* payload, LsSubsecond unit, int64_t reference_ns,
                     int64_t& time_ns) noexcept {
  const uint8_t* t = payload + kLsTrailer;
  if (!layout.v4) {
    const int64_t micros = ls_le32(t);
    if (micros >= 1'000'000) return false;
    // The second that puts the time nearest the reference (ties to the earlier one): the reference is the
    // previous packet's time carried forward, or the DIFOP date, or the host clock (see LeishenCore).
    const int64_t sub_ns = micros * 1000;
    const int64_t x = reference_ns - sub_ns - kNsPerSecond / 2;
    const int64_t second = x >= 0 ? (x + kNsPerSecond - 1) / kNsPerSecond : -((-x) / kNsPerSecond);
    time_ns = second * kNsPerSecond + sub_ns;
    return true;
  }
  int64_t seconds = 0;
  if (t[0] == kPtpMarker) {
    for (int i = 1; i < 6; ++i) seconds = (seconds << 8) | t[i];  // 40-bit big-endian PTP seconds
  } else if (!civil_bytes_to_seconds(t, seconds)) {
    return false;
  }
  const int64_t sub = ls_le32(t + 6);
  const int64_t sub_ns = unit == LsSubsecond::kMicroseconds ? sub * 1000 : sub;
  if (sub_ns >= kNsPerSecond || seconds > kMaxSeconds) return false;
  time_ns = seconds * kNsPerSecond + sub_ns;
  return true;
}

void ls_write_trailer_time(const LsLayout& layout, int64_t time_ns, uint8_t* payload) noexcept {
  uint8_t* t = payload + kLsTrailer;
  const int64_t seconds = time_ns / kNsPerSecond;
  const int64_t sub_ns = time_ns % kNsPerSecond;
  if (!layout.v4) {
    ls_put_le32(t, static_cast<uint32_t>(sub_ns / 1000));
    return;
  }
  seconds_to_civil_bytes(seconds, t);
  ls_put_le32(t + 6, static_cast<uint32_t>(sub_ns));  // GPS mode: nanoseconds (vendor SDK)
}

PacketError parse_leishen_difop(const LsLayout& layout, int lasers, std::span<const uint8_t> payload,
                                LsDifop& out) noexcept {
  if (payload.size() < static_cast<std::size_t>(kLsDifopBytes)) return PacketError::kTruncated;
  if (!std::equal(kDifopId.begin(), kDifopId.end(), payload.begin())) return PacketError::kBadMagic;
  if (payload.size() > static_cast<std::size_t>(kLsDifopBytes)) return PacketError::kWrongModel;
  const uint8_t* p = payload.data();
  out.rpm = static_cast<uint16_t>((uint32_t{p[kDifopRpm]} << 8) | p[kDifopRpm + 1]);
  if (layout.v4) {
    out.subsecond = p[kDifopTimeService] == 2 ? LsSubsecond::kMicroseconds : LsSubsecond::kNanoseconds;
    return PacketError::kNone;
  }
  out.has_date = civil_bytes_to_seconds(p + kDifopDate, out.date_seconds);
  out.has_angles = layout.difop_angles;
  const int n = std::min(lasers, kMaxLasers);
  for (int k = 0; k < n; ++k) {
    const int index = layout.difop_c32_order ? c32_difop_index(k) : k;
    const uint8_t* a = p + kDifopAngles + 2 * index;
    const auto raw = static_cast<int16_t>(static_cast<uint16_t>((uint32_t{a[0]} << 8) | a[1]));
    out.elevation_deg[static_cast<std::size_t>(k)] = static_cast<float>(raw) * 0.01f;
  }
  return PacketError::kNone;
}

std::array<uint8_t, kLsDifopBytes> make_leishen_difop(const LsLayout& layout, const Calibration& calibration,
                                                      uint16_t rpm, int64_t time_ns) {
  std::array<uint8_t, kLsDifopBytes> p{};
  std::copy(kDifopId.begin(), kDifopId.end(), p.begin());
  p[kDifopRpm] = static_cast<uint8_t>(rpm >> 8);
  p[kDifopRpm + 1] = static_cast<uint8_t>(rpm);
  if (layout.v4) {
    p[kDifopTimeService] = 0;  // GPS
    p[kDifopVersion + 2] = 0x04;
    return p;
  }
  p[kDifopVersion] = 0x03;
  seconds_to_civil_bytes(time_ns / kNsPerSecond, p.data() + kDifopDate);
  for (int k = 0; k < calibration.lasers && k < 32; ++k) {
    const int index = layout.difop_c32_order ? c32_difop_index(k) : k;
    const auto raw =
        static_cast<int16_t>(std::lround(calibration.laser[static_cast<std::size_t>(k)].elevation_deg * 100.0f));
    const auto u = static_cast<uint16_t>(raw);
    p[static_cast<std::size_t>(kDifopAngles + 2 * index)] = static_cast<uint8_t>(u >> 8);
    p[static_cast<std::size_t>(kDifopAngles + 2 * index + 1)] = static_cast<uint8_t>(u);
  }
  return p;
}

}  // namespace drivable::drivers
