#include "pipeline/output/grid_encoder.h"

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "pipeline/output/cell_codec.h"

namespace drivable::pipeline::output {

GridEncoderOptions GridEncoderOptions::from(const config::OutputConfig& output) {
  GridEncoderOptions o;
  o.max_datagram_bytes = output.max_datagram_bytes;
  o.height_layer = output.height_layer;
  o.confidence_layer = output.confidence_layer;
  return o;
}

GridEncoder::GridEncoder(const config::GridConfig& grid, const GridEncoderOptions& options)
    : grid_(grid), options_(options) {
  if (grid.rows <= 0 || grid.cols <= 0 || grid.rows > std::numeric_limits<uint16_t>::max() ||
      grid.cols > std::numeric_limits<uint16_t>::max()) {
    throw std::invalid_argument("grid of " + std::to_string(grid.rows) + " x " + std::to_string(grid.cols) +
                                " cells: the grid protocol carries 1..65535 cells per side");
  }
  if (options.max_datagram_bytes < static_cast<int>(kDatagramHeaderBytes) + 64 || options.max_datagram_bytes > 65507) {
    throw std::invalid_argument("max_datagram_bytes " + std::to_string(options.max_datagram_bytes) + " out of range");
  }
  const std::size_t cells = static_cast<std::size_t>(grid.rows) * static_cast<std::size_t>(grid.cols);
  std::size_t max_bytes = kFrameHeaderBytes + packed2_bytes(cells);
  if (options.height_layer) max_bytes += max_height_bytes(cells);
  if (options.confidence_layer) max_bytes += max_confidence_bytes(cells);
  payload_per_datagram_ = static_cast<std::size_t>(options.max_datagram_bytes) - kDatagramHeaderBytes;
  const std::size_t max_datagrams = (max_bytes + payload_per_datagram_ - 1) / payload_per_datagram_;
  if (max_datagrams > std::numeric_limits<uint16_t>::max() || max_bytes > std::numeric_limits<uint32_t>::max()) {
    throw std::invalid_argument("grid too large for the fragment count of the grid protocol");
  }
  frame_.assign(max_bytes, 0);
  datagrams_.assign(max_datagrams * static_cast<std::size_t>(options.max_datagram_bytes), 0);
  datagram_lengths_.assign(max_datagrams, 0);
}

std::span<const uint8_t> GridEncoder::datagram(std::size_t i) const noexcept {
  if (i >= datagram_count_) return {};
  return {datagrams_.data() + i * static_cast<std::size_t>(options_.max_datagram_bytes), datagram_lengths_[i]};
}

EncodeStatus GridEncoder::encode(const OutputGrid& grid, const GridFrameMeta& meta) noexcept {
  const std::size_t cells = static_cast<std::size_t>(grid_.rows) * static_cast<std::size_t>(grid_.cols);
  if (grid.rows != grid_.rows || grid.cols != grid_.cols || grid.cls.size() != cells ||
      (options_.height_layer && grid.height_m.size() != cells) ||
      (options_.confidence_layer && grid.confidence.size() != cells)) {
    return EncodeStatus::kGridMismatch;
  }
  FrameHeader h;
  h.sequence = meta.sequence;
  h.scan_time_ns = meta.scan_time_ns;
  h.sensor_set = meta.sensor_set;
  h.rows = static_cast<uint16_t>(grid.rows);
  h.cols = static_cast<uint16_t>(grid.cols);
  h.cell_m = grid.cell_m;
  h.vehicle_row = grid.vehicle_row;
  h.vehicle_col = grid.vehicle_col;
  h.flags = static_cast<uint8_t>((meta.pose.valid ? kFlagPoseValid : 0) | (meta.scan_complete ? kFlagScanComplete : 0));
  h.pose_x = meta.pose.x;
  h.pose_y = meta.pose.y;
  h.pose_z = meta.pose.z;
  h.pose_roll = meta.pose.roll;
  h.pose_pitch = meta.pose.pitch;
  h.pose_yaw = meta.pose.yaw;

  uint8_t* body = frame_.data() + kFrameHeaderBytes;
  const std::span<const uint8_t> cls(grid.cls.data(), cells);
  // The run code wins on every scene with structure; packed2 bounds the worst case (noise) at 2 bits per cell.
  const std::size_t packed = packed2_bytes(cells);
  std::size_t n = encode_classes_run(cls, grid.cols, std::span<uint8_t>(body, packed));
  h.encoding = CellEncoding::kRun;
  if (n == 0 || n >= packed) {
    n = encode_classes_packed2(cls, std::span<uint8_t>(body, packed));
    h.encoding = CellEncoding::kPacked2;
  }
  h.class_bytes = static_cast<uint32_t>(n);
  std::size_t pos = kFrameHeaderBytes + n;
  if (options_.height_layer) {
    const std::size_t k = encode_heights(cls, std::span<const float>(grid.height_m.data(), cells),
                                         std::span<uint8_t>(frame_.data() + pos, frame_.size() - pos));
    h.height_bytes = static_cast<uint32_t>(k);
    // A grid whose cells are all unknown has an empty height section; the layer bit then stays clear.
    if (k > 0) h.layers |= kLayerHeight;
    pos += k;
  }
  if (options_.confidence_layer) {
    const std::size_t k = encode_confidence(cls, std::span<const float>(grid.confidence.data(), cells),
                                            std::span<uint8_t>(frame_.data() + pos, frame_.size() - pos));
    h.confidence_bytes = static_cast<uint32_t>(k);
    if (k > 0) h.layers |= kLayerConfidence;
    pos += k;
  }
  h.frame_bytes = static_cast<uint32_t>(pos);
  write_frame_header(h, frame_.data());
  h.crc32c = frame_crc(std::span<const uint8_t>(frame_.data(), pos));
  le::put_u32(frame_.data() + kCrcOffset, h.crc32c);
  frame_bytes_ = pos;
  header_ = h;

  const std::size_t count = (pos + payload_per_datagram_ - 1) / payload_per_datagram_;
  datagram_bytes_total_ = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t offset = i * payload_per_datagram_;
    const std::size_t len = std::min(payload_per_datagram_, pos - offset);
    uint8_t* d = datagrams_.data() + i * static_cast<std::size_t>(options_.max_datagram_bytes);
    DatagramHeader dh;
    dh.frame_id = static_cast<uint32_t>(meta.sequence);
    dh.frame_bytes = static_cast<uint32_t>(pos);
    dh.fragment_index = static_cast<uint16_t>(i);
    dh.fragment_count = static_cast<uint16_t>(count);
    dh.offset = static_cast<uint32_t>(offset);
    write_datagram_header(dh, d);
    std::memcpy(d + kDatagramHeaderBytes, frame_.data() + offset, len);
    datagram_lengths_[i] = static_cast<uint16_t>(kDatagramHeaderBytes + len);
    datagram_bytes_total_ += kDatagramHeaderBytes + len;
  }
  datagram_count_ = count;
  return EncodeStatus::kOk;
}

}  // namespace drivable::pipeline::output
