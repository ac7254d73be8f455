#include "pipeline/output/grid_protocol.h"

#include <bit>
#include <cstring>

#include "pipeline/output/crc32c.h"

namespace drivable::pipeline::output {
namespace {

void put_f32(uint8_t* p, float v) noexcept { le::put_u32(p, std::bit_cast<uint32_t>(v)); }
void put_f64(uint8_t* p, double v) noexcept { le::put_u64(p, std::bit_cast<uint64_t>(v)); }
float get_f32(const uint8_t* p) noexcept { return std::bit_cast<float>(le::get_u32(p)); }
double get_f64(const uint8_t* p) noexcept { return std::bit_cast<double>(le::get_u64(p)); }

}  // namespace

void write_frame_header(const FrameHeader& h, uint8_t* out) noexcept {
  std::memset(out, 0, kFrameHeaderBytes);
  le::put_u32(out + 0, kFrameMagic);
  le::put_u16(out + 4, h.version);
  le::put_u16(out + 6, h.header_bytes);
  le::put_u32(out + 8, h.crc32c);
  le::put_u32(out + 12, h.frame_bytes);
  le::put_u64(out + 16, h.sequence);
  le::put_u64(out + 24, static_cast<uint64_t>(h.scan_time_ns));
  le::put_u32(out + 32, h.sensor_set);
  le::put_u16(out + 36, h.rows);
  le::put_u16(out + 38, h.cols);
  put_f32(out + 40, h.cell_m);
  le::put_u32(out + 44, static_cast<uint32_t>(h.vehicle_row));
  le::put_u32(out + 48, static_cast<uint32_t>(h.vehicle_col));
  out[52] = static_cast<uint8_t>(h.encoding);
  out[53] = h.layers;
  out[54] = h.flags;
  put_f64(out + 56, h.pose_x);
  put_f64(out + 64, h.pose_y);
  put_f64(out + 72, h.pose_z);
  put_f64(out + 80, h.pose_roll);
  put_f64(out + 88, h.pose_pitch);
  put_f64(out + 96, h.pose_yaw);
  le::put_u32(out + 104, h.class_bytes);
  le::put_u32(out + 108, h.height_bytes);
  le::put_u32(out + 112, h.confidence_bytes);
}

std::optional<FrameHeader> parse_frame_header(std::span<const uint8_t> frame) noexcept {
  if (frame.size() < kFrameHeaderBytes) return std::nullopt;
  const uint8_t* in = frame.data();
  if (le::get_u32(in) != kFrameMagic) return std::nullopt;
  FrameHeader h;
  h.version = le::get_u16(in + 4);
  h.header_bytes = le::get_u16(in + 6);
  if (h.version != kProtocolVersion || h.header_bytes < kFrameHeaderBytes) return std::nullopt;
  h.crc32c = le::get_u32(in + 8);
  h.frame_bytes = le::get_u32(in + 12);
  h.sequence = le::get_u64(in + 16);
  h.scan_time_ns = static_cast<int64_t>(le::get_u64(in + 24));
  h.sensor_set = le::get_u32(in + 32);
  h.rows = le::get_u16(in + 36);
  h.cols = le::get_u16(in + 38);
  h.cell_m = get_f32(in + 40);
  h.vehicle_row = static_cast<int32_t>(le::get_u32(in + 44));
  h.vehicle_col = static_cast<int32_t>(le::get_u32(in + 48));
  const uint8_t encoding = in[52];
  if (encoding > static_cast<uint8_t>(CellEncoding::kRun)) return std::nullopt;
  h.encoding = static_cast<CellEncoding>(encoding);
  h.layers = in[53];
  h.flags = in[54];
  h.pose_x = get_f64(in + 56);
  h.pose_y = get_f64(in + 64);
  h.pose_z = get_f64(in + 72);
  h.pose_roll = get_f64(in + 80);
  h.pose_pitch = get_f64(in + 88);
  h.pose_yaw = get_f64(in + 96);
  h.class_bytes = le::get_u32(in + 104);
  h.height_bytes = le::get_u32(in + 108);
  h.confidence_bytes = le::get_u32(in + 112);
  // Sizes must add up exactly, in 64 bits so that hostile values cannot wrap.
  const uint64_t total = uint64_t{h.header_bytes} + h.class_bytes + h.height_bytes + h.confidence_bytes;
  if (total != h.frame_bytes || h.frame_bytes != frame.size()) return std::nullopt;
  if (((h.layers & kLayerHeight) == 0) != (h.height_bytes == 0)) return std::nullopt;
  if (((h.layers & kLayerConfidence) == 0) != (h.confidence_bytes == 0)) return std::nullopt;
  if (!(h.cell_m > 0.0f)) return std::nullopt;
  return h;
}

void write_datagram_header(const DatagramHeader& h, uint8_t* out) noexcept {
  le::put_u32(out + 0, kDatagramMagic);
  le::put_u16(out + 4, h.version);
  le::put_u16(out + 6, h.header_bytes);
  le::put_u32(out + 8, h.frame_id);
  le::put_u32(out + 12, h.frame_bytes);
  le::put_u16(out + 16, h.fragment_index);
  le::put_u16(out + 18, h.fragment_count);
  le::put_u32(out + 20, h.offset);
}

std::optional<DatagramHeader> parse_datagram_header(std::span<const uint8_t> datagram) noexcept {
  if (datagram.size() < kDatagramHeaderBytes) return std::nullopt;
  const uint8_t* in = datagram.data();
  if (le::get_u32(in) != kDatagramMagic) return std::nullopt;
  DatagramHeader h;
  h.version = le::get_u16(in + 4);
  h.header_bytes = le::get_u16(in + 6);
  if (h.version != kProtocolVersion || h.header_bytes < kDatagramHeaderBytes || h.header_bytes > datagram.size()) {
    return std::nullopt;
  }
  h.frame_id = le::get_u32(in + 8);
  h.frame_bytes = le::get_u32(in + 12);
  h.fragment_index = le::get_u16(in + 16);
  h.fragment_count = le::get_u16(in + 18);
  h.offset = le::get_u32(in + 20);
  const uint64_t payload = datagram.size() - h.header_bytes;
  if (h.fragment_count == 0 || h.fragment_index >= h.fragment_count) return std::nullopt;
  if (h.frame_bytes < kFrameHeaderBytes || payload == 0) return std::nullopt;
  if (uint64_t{h.offset} + payload > h.frame_bytes) return std::nullopt;
  return h;
}

uint32_t frame_crc(std::span<const uint8_t> frame) noexcept {
  if (frame.size() < kCrcOffset + 4) return crc32c(frame);
  static constexpr uint8_t kZero[4] = {0, 0, 0, 0};
  uint32_t c = crc32c(frame.first(kCrcOffset));
  c = crc32c(std::span<const uint8_t>(kZero, 4), c);
  return crc32c(frame.subspan(kCrcOffset + 4), c);
}

}  // namespace drivable::pipeline::output
