// The drivable-grid stream, version 1, as types and byte-level (de)serialisers. docs/grid-protocol.md is the
// normative description; every offset and value here is part of the wire format (little-endian throughout).
//
// A frame = FrameHeader (kFrameHeaderBytes) + class section + optional height section + optional confidence section.
// A frame travels in one or more datagrams, each = DatagramHeader (kDatagramHeaderBytes) + a slice of the frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace drivable::pipeline::output {

inline constexpr uint32_t kFrameMagic = 0x47565244u;     // bytes "DRVG"
inline constexpr uint32_t kDatagramMagic = 0x44565244u;  // bytes "DRVD"
inline constexpr uint16_t kProtocolVersion = 1;
inline constexpr std::size_t kFrameHeaderBytes = 120;
inline constexpr std::size_t kDatagramHeaderBytes = 24;
inline constexpr std::size_t kCrcOffset = 8;  // CRC-32C of the frame computed with these 4 bytes zero

// How the class section is coded (docs/grid-protocol.md, "Class section").
enum class CellEncoding : uint8_t {
  kPacked2 = 0,  // 2 bits per cell, 4 cells per byte, first cell in the low bits
  kRun = 1,      // run-length tokens: literal class runs and copy-the-row-above runs
};

// Bits of FrameHeader::layers.
inline constexpr uint8_t kLayerHeight = 0x01;      // height section present
inline constexpr uint8_t kLayerConfidence = 0x02;  // confidence section present

// Bits of FrameHeader::flags.
inline constexpr uint8_t kFlagPoseValid = 0x01;
inline constexpr uint8_t kFlagScanComplete = 0x02;  // the scan ended at the cut (not flushed / partial)

struct FrameHeader {
  uint16_t version = kProtocolVersion;
  uint16_t header_bytes = kFrameHeaderBytes;
  uint32_t crc32c = 0;
  uint32_t frame_bytes = 0;   // header + every section
  uint64_t sequence = 0;      // frames sent by this daemon since start, from 0
  int64_t scan_time_ns = 0;   // end time of the scan (ns since epoch; capture time in replay)
  uint32_t sensor_set = 0;    // bit i = sensor i (configuration order) contributed to the frame
  uint16_t rows = 0;          // cells along x (forward)
  uint16_t cols = 0;          // cells along y (left)
  float cell_m = 0.0f;        // cell edge, metres
  int32_t vehicle_row = 0;    // cell containing the vehicle origin; row r covers x in [(r - vehicle_row) * cell_m, +cell_m)
  int32_t vehicle_col = 0;    // column c covers y in [(c - vehicle_col) * cell_m, +cell_m)
  CellEncoding encoding = CellEncoding::kRun;
  uint8_t layers = 0;
  uint8_t flags = 0;
  // Ego pose in the odometry frame at the scan time: metres and radians, x forward, y left, z up.
  double pose_x = 0.0, pose_y = 0.0, pose_z = 0.0;
  double pose_roll = 0.0, pose_pitch = 0.0, pose_yaw = 0.0;
  uint32_t class_bytes = 0;
  uint32_t height_bytes = 0;
  uint32_t confidence_bytes = 0;

  [[nodiscard]] std::size_t cells() const noexcept { return static_cast<std::size_t>(rows) * cols; }
};

struct DatagramHeader {
  uint16_t version = kProtocolVersion;
  uint16_t header_bytes = kDatagramHeaderBytes;
  uint32_t frame_id = 0;      // low 32 bits of FrameHeader::sequence
  uint32_t frame_bytes = 0;   // size of the whole frame being carried
  uint16_t fragment_index = 0;
  uint16_t fragment_count = 0;
  uint32_t offset = 0;        // byte offset of this datagram's payload inside the frame
};

// Writes exactly kFrameHeaderBytes at `out` (the CRC field as given in the header).
void write_frame_header(const FrameHeader& h, uint8_t* out) noexcept;
// nullopt when the bytes are too short, the magic or version is wrong, or the declared sizes disagree.
[[nodiscard]] std::optional<FrameHeader> parse_frame_header(std::span<const uint8_t> frame) noexcept;

void write_datagram_header(const DatagramHeader& h, uint8_t* out) noexcept;
// nullopt when the datagram is shorter than its header or the magic/version/fields are inconsistent.
[[nodiscard]] std::optional<DatagramHeader> parse_datagram_header(std::span<const uint8_t> datagram) noexcept;

// CRC-32C of a whole frame with its CRC field taken as zero.
[[nodiscard]] uint32_t frame_crc(std::span<const uint8_t> frame) noexcept;

// Little-endian field access, shared by the encoder, the receiver and the tests.
namespace le {
inline void put_u16(uint8_t* p, uint16_t v) noexcept {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
}
inline void put_u32(uint8_t* p, uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
inline void put_u64(uint8_t* p, uint64_t v) noexcept {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
[[nodiscard]] inline uint16_t get_u16(const uint8_t* p) noexcept {
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
[[nodiscard]] inline uint32_t get_u32(const uint8_t* p) noexcept {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
[[nodiscard]] inline uint64_t get_u64(const uint8_t* p) noexcept {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
}  // namespace le

}  // namespace drivable::pipeline::output
