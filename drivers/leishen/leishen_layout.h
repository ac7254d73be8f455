// The Leishen-specific part of a model table: protocol generation, trailer offsets, model byte, units.
// SensorModel::variant of a Leishen model is an LsVariant. Facts: ../shared/specs/lidar-packets.md §4.
#pragma once

#include <cstdint>

#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

enum class LsVariant : int { kC16V3 = 0, kC32V3, kC16V4, kC32V4, kC32W, kCount };

struct LsLayout {
  LsVariant variant = LsVariant::kC16V3;
  bool v4 = false;  // V4.0 trailer (1212 bytes) instead of V3.0 (1206 bytes), §4.1
  int packet_bytes = 1206;
  int sequences_per_block = 2;    // C16: two 16-laser sequences per block; C32/C32W: one (§4.3)
  int return_mode_offset = 1204;  // 0x39 = dual (§4.1)
  int model_offset = 1205;        // model byte (§4.1, §4.6)
  uint8_t model_byte = 0x10;
  double group_period_us = 50.0;  // one firing sequence (choice, see the doc: the vendor timing is unconfirmed)
  float lens_r_m = 0.0f;          // optical-centre offset R and its angle theta0 (§4.5)
  float lens_theta0_deg = 0.0f;
  bool difop_angles = false;  // V3.0: vertical angles from DIFOP @245, checked against the nominal table
  float difop_tolerance_deg = 1.5f;
  bool difop_c32_order = false;  // C32 V3.0 DIFOP lists the angles ascending (§4.1 remap table)
};

inline constexpr int kLsBlocks = 12;
inline constexpr int kLsBlockBytes = 100;
inline constexpr int kLsRecords = 32;
inline constexpr int kLsDifopBytes = 1206;
inline constexpr int kLsTrailer = 1200;  // first trailer byte (time)
inline constexpr uint8_t kLsDualCode = 0x39;
inline constexpr uint8_t kLsSingleCode = 0x37;

const LsLayout& leishen_layout(LsVariant variant) noexcept;
inline const LsLayout& leishen_layout(const SensorModel& model) noexcept {
  return leishen_layout(static_cast<LsVariant>(model.variant));
}

}  // namespace drivable::drivers
