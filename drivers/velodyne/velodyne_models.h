// The facts of each Velodyne model that the family's decoder loop and encoder need, beyond SensorModel.
// Numbers come from ../shared/specs/lidar-packets.md §1 and §2 (the section is named beside each table).
#pragma once

#include <cstdint>

#include "drivers/common/sensor_model.h"

namespace drivable::drivers::velodyne {

inline constexpr int kPacketBytes = 1206;
inline constexpr int kBlocks = 12;
inline constexpr int kBlockBytes = 100;
inline constexpr int kRecordsPerBlock = 32;
inline constexpr int kTimestampOffset = 1200;  // u32 LE, microseconds past the hour
inline constexpr int kModeOffset = 1204;       // return mode (HDL-64E: status type)
inline constexpr int kProductOffset = 1205;    // product id (HDL-64E: status value)
inline constexpr int kPositionBytes = 512;

// Block flags as the u16 LE reads them (§2.1); the bank gives the laser-id offset 0 / 32 / 64 / 96.
inline constexpr uint16_t kBank0 = 0xEEFF;
inline constexpr uint16_t kBank1 = 0xDDFF;
inline constexpr uint16_t kBank2 = 0xCCFF;
inline constexpr uint16_t kBank3 = 0xBBFF;

// Return-mode byte values (§2.1).
inline constexpr uint8_t kModeStrongest = 0x37;
inline constexpr uint8_t kModeLast = 0x38;
inline constexpr uint8_t kModeDual = 0x39;

enum class Layout : uint8_t {
  kVlp16,     // one bank, two 16-laser sequences per block (§2.2)
  kSingle32,  // one bank, one 32-laser sequence per block: VLP-32C, HDL-32E (§2.3, §2.4)
  kHdl64,     // upper (0xEEFF) and lower (0xDDFF) blocks alternate; a pair is one firing (§2.5)
  kVls128,    // four banks; four blocks of one sequence share the azimuth (§2.6)
};

struct Facts {
  Layout layout = Layout::kSingle32;
  int blocks_per_column = 1;   // blocks of one firing in single-return mode
  int groups_per_block = 1;    // firing groups (sequences) inside one block: VLP-16 has 2
  int records_per_group = 32;  // records of one group inside a block
  double group_period_us = 0;  // time between two firing groups
  // Added to the sensor packet time to get the time of the first firing (VLS-128: top of hour is aligned with
  // the 4th firing group).
  double packet_time_offset_us = 0;
  uint8_t product_id = 0;      // @1205 as sent by this model
  uint8_t product_id_alt = 0;  // another value seen for it (0 = none)
  bool has_mode_byte = true;   // HDL-64E uses @1204/@1205 for its status stream
  bool has_dual = true;
  // Single-return column period = groups_per_block * group_period_us.
  [[nodiscard]] double column_period_us() const noexcept { return groups_per_block * group_period_us; }
  [[nodiscard]] int columns_single() const noexcept { return kBlocks / blocks_per_column; }
  // Dual: two blocks per bank and firing; VLS-128 keeps one sequence (8 blocks + 4 padding) per packet.
  [[nodiscard]] int columns_dual() const noexcept {
    return layout == Layout::kVls128 ? 1 : kBlocks / (2 * blocks_per_column);
  }
};

// The facts of a Velodyne SensorModel (model.variant indexes the family's table).
const Facts& facts(const SensorModel& model) noexcept;

// True for the @1205 product ids Velodyne sensors send (§2.1 table), of any model.
bool is_velodyne_product_id(uint8_t id) noexcept;

}  // namespace drivable::drivers::velodyne
