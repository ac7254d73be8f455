// The RoboSense-specific part of a model table: where the bytes of its MSOP and DIFOP packets are and what they
// mean. SensorModel::variant of a RoboSense model is an RsVariant; robosense_layout() maps it to this data.
// Facts come from ../shared/specs/lidar-packets.md §3 (section numbers in the tables in robosense_models.cc).
#pragma once

#include <array>
#include <cstdint>

#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

enum class RsVariant : int { kRs16 = 0, kRs32, kHelios, kHelios16P, kRuby, kBpearlV3, kBpearlV4, kCount };

// MSOP header timestamp encodings (§3.2, §3.4).
enum class RsTimeFormat : uint8_t {
  kCalendar,       // year-2000, month, day, hour, minute, second, u16 ms, u16 us (UTC)
  kSecondsMicros,  // 6-byte seconds + 4-byte microseconds since the epoch
};

// How the two returns of a dual-return packet are laid out (§3.2, §3.3, §3.5).
enum class RsDualStyle : uint8_t {
  kRecordHalves,  // one firing per block: records 0-15 = return A, 16-31 = return B (RS-16, Helios-16P)
  kBlockPairs,    // blocks 2i and 2i+1 are the two returns of one firing (RS-32, Helios, Bpearl)
  kRetId,         // one return per block, byte 1 of the block says which; a firing's blocks share an azimuth (Ruby)
};

// DIFOP angle table encodings (§3.1, §3.2).
enum class RsAngleFormat : uint8_t {
  kRs16Pitch,  // @1165, 16 x unsigned 24-bit 0.0001 deg, lasers 0-7 negative; no horizontal offsets
  kSignMilli,  // sign byte + u16, 0.001 deg (RS-32)
  kSignCenti,  // sign byte + u16, 0.01 deg (Helios, Ruby, Bpearl)
};

struct RsLayout {
  RsVariant variant = RsVariant::kRs16;
  std::array<uint8_t, 8> msop_id{};  // leading id bytes of an MSOP packet
  int msop_id_bytes = 8;
  int header_bytes = 42;  // blocks start here
  int blocks = 12;
  int block_bytes = 100;
  int records = 32;             // distance records per block
  uint8_t flag0 = 0xFF;         // block byte 0
  uint8_t flag1 = 0xEE;         // block byte 1; ignored when dual_style == kRetId (it is the return id)
  int sequences_per_block = 1;  // single-return firing sequences per block (2: RS-16, Helios-16P)
  RsDualStyle dual_style = RsDualStyle::kBlockPairs;
  bool dual_first_is_strongest = true;  // return A / first block of a pair is the strongest one
  int time_offset = 20;
  RsTimeFormat time_format = RsTimeFormat::kCalendar;
  int resolution_byte = -1;  // header byte selecting 2.5 mm (1) or 5 mm (0); -1 = fixed unit
  double distance_unit_m = 0.005;
  double group_period_us = 55.5;              // one firing sequence
  std::array<float, kMaxLasers> firing_us{};  // per laser id, from the start of its sequence
  RsAngleFormat angle_format = RsAngleFormat::kSignCenti;
  int vertical_offset = 468;     // DIFOP offset of the vertical angle table
  int horizontal_offset = 564;   // DIFOP offset of the horizontal offsets; -1 = none
  int difop_reversal_byte = -1;  // DIFOP byte that, when non-zero, mirrors the azimuth (Bpearl @337)
  uint8_t mode_dual = 0x00;      // DIFOP @300 return-mode codes
  uint8_t mode_strongest = 0x01;
  uint8_t mode_last = 0x02;
  float lens_rx_m = 0.0f;  // rs_driver lens-centre offsets (RX, RZ); RY is not used by the formula
  float lens_rz_m = 0.0f;
  int type_byte = -1;  // header byte carrying the LiDAR type where known; -1 = not checked
};

inline constexpr int kRsPacketBytes = 1248;  // MSOP and DIFOP payloads of every model here (§3.1)
inline constexpr int kRsDifopRpmOffset = 8;
inline constexpr int kRsDifopReturnModeOffset = 300;
inline constexpr std::array<uint8_t, 8> kRsDifopId = {0xA5, 0xFF, 0x00, 0x5A, 0x11, 0x11, 0x55, 0x55};

const RsLayout& robosense_layout(RsVariant variant) noexcept;
inline const RsLayout& robosense_layout(const SensorModel& model) noexcept {
  return robosense_layout(static_cast<RsVariant>(model.variant));
}

}  // namespace drivable::drivers
