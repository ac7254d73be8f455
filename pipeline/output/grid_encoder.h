// OutputGrid -> one grid frame -> datagrams of at most max_datagram_bytes, into buffers sized once at construction.
// encode() is hot path: no allocation, no exceptions, no I/O.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "config/config.h"
#include "pipeline/output/grid_protocol.h"
#include "pipeline/stages/stage.h"

namespace drivable::pipeline::output {

struct GridEncoderOptions {
  int max_datagram_bytes = 1472;  // UDP payload per datagram (no IP fragmentation on a 1500-byte MTU)
  bool height_layer = false;
  bool confidence_layer = false;

  static GridEncoderOptions from(const config::OutputConfig& output);
};

// What the frame header says besides the grid itself.
struct GridFrameMeta {
  uint64_t sequence = 0;
  int64_t scan_time_ns = 0;
  uint32_t sensor_set = 0;
  EgoPose pose;
  bool scan_complete = true;
};

enum class EncodeStatus : uint8_t {
  kOk = 0,
  kGridMismatch,  // the grid's size is not the configured one the buffers were sized for
};

class GridEncoder {
 public:
  // Setup: sizes every buffer for `grid` (throws std::invalid_argument on a grid the protocol cannot carry).
  GridEncoder(const config::GridConfig& grid, const GridEncoderOptions& options);

  [[nodiscard]] EncodeStatus encode(const OutputGrid& grid, const GridFrameMeta& meta) noexcept;

  // Results of the last successful encode(), valid until the next call.
  [[nodiscard]] std::span<const uint8_t> frame() const noexcept { return {frame_.data(), frame_bytes_}; }
  [[nodiscard]] const FrameHeader& header() const noexcept { return header_; }
  [[nodiscard]] std::size_t datagram_count() const noexcept { return datagram_count_; }
  [[nodiscard]] std::span<const uint8_t> datagram(std::size_t i) const noexcept;
  [[nodiscard]] std::size_t datagram_bytes_total() const noexcept { return datagram_bytes_total_; }

  [[nodiscard]] std::size_t max_frame_bytes() const noexcept { return frame_.size(); }
  [[nodiscard]] std::size_t max_datagrams() const noexcept { return datagram_lengths_.size(); }
  [[nodiscard]] const GridEncoderOptions& options() const noexcept { return options_; }

 private:
  config::GridConfig grid_;
  GridEncoderOptions options_;
  std::size_t payload_per_datagram_ = 0;
  std::vector<uint8_t> frame_;
  std::vector<uint8_t> datagrams_;  // max_datagrams slots of max_datagram_bytes each
  std::vector<uint16_t> datagram_lengths_;
  std::size_t frame_bytes_ = 0;
  std::size_t datagram_count_ = 0;
  std::size_t datagram_bytes_total_ = 0;
  FrameHeader header_;
};

}  // namespace drivable::pipeline::output
