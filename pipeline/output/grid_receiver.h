// The receiver library users link to read the drivable-grid stream (docs/grid-protocol.md): feed it datagrams in
// any order, it reassembles frames, checks their CRC-32C and decodes them. Incomplete, corrupt, late and duplicated
// data are dropped and counted; no input, however malformed, makes it read or write out of bounds.
// Memory is allocated at construction only (sized by ReceiverOptions); accept() does not allocate or throw.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pipeline/output/grid_protocol.h"

namespace drivable::pipeline::output {

struct ReceiverOptions {
  std::size_t max_frame_bytes = 2u << 20;  // larger frames are dropped (counted frames_too_large)
  std::size_t max_cells = 1u << 21;        // decoded grid capacity (rows * cols)
  int reassembly_slots = 4;                // frames reassembled at once (reordering depth, in frames)
};

// One decoded frame, owned by the receiver; valid until the next accept().
struct GridFrame {
  FrameHeader header;
  std::span<const uint8_t> cls;         // CellClass per cell, row-major (rows along x, columns along y)
  std::span<const float> height_m;      // empty unless the height layer is present; NaN = no value
  std::span<const float> confidence;    // empty unless the confidence layer is present
  uint16_t fragments = 0;
  std::size_t datagram_bytes = 0;       // UDP payload bytes of every fragment, headers included
  int64_t first_receive_ns = 0;         // receive times of the first and last fragment (caller's clock)
  int64_t last_receive_ns = 0;
};

enum class ReceiveStatus : uint8_t {
  kStored = 0,      // fragment kept, frame not complete yet
  kFrameComplete,   // frame() holds a new decoded frame
  kBadDatagram,     // not a datagram of this protocol, or inconsistent with its frame's other fragments
  kDuplicate,       // fragment already held, or of a frame already delivered
  kLate,            // fragment of a frame older than every frame being reassembled, no slot left
  kTooLarge,        // frame larger than max_frame_bytes
  kCorrupt,         // frame complete but its CRC is wrong
  kMalformed,       // CRC right but the header or a section does not decode (sender bug)
};

const char* to_string(ReceiveStatus s) noexcept;

struct ReceiverCounters {
  uint64_t datagrams = 0;
  uint64_t bytes = 0;
  uint64_t frames = 0;               // delivered
  uint64_t bad_datagrams = 0;
  uint64_t duplicate_datagrams = 0;
  uint64_t late_datagrams = 0;
  uint64_t frames_incomplete = 0;    // evicted or flushed with fragments missing
  uint64_t frames_corrupt = 0;       // CRC mismatch
  uint64_t frames_malformed = 0;
  uint64_t frames_too_large = 0;     // counted once per datagram of such a frame
};

class GridReceiver {
 public:
  explicit GridReceiver(const ReceiverOptions& options = {});

  // `receive_ns`: the caller's receive time of the datagram (any clock; only reported back in GridFrame).
  ReceiveStatus accept(std::span<const uint8_t> datagram, int64_t receive_ns = 0) noexcept;
  [[nodiscard]] const GridFrame& frame() const noexcept { return frame_; }
  // End of input: frames still missing fragments are dropped and counted incomplete.
  void flush() noexcept;
  [[nodiscard]] const ReceiverCounters& counters() const noexcept { return counters_; }

 private:
  struct Slot {
    bool used = false;
    uint32_t frame_id = 0;
    uint32_t frame_bytes = 0;
    uint16_t fragment_count = 0;
    uint16_t fragments_held = 0;
    std::size_t payload_bytes = 0;
    std::size_t datagram_bytes = 0;
    int64_t first_receive_ns = 0;
    int64_t last_receive_ns = 0;
    std::vector<uint8_t> held;   // one flag per fragment index
    std::vector<uint8_t> bytes;  // the frame being reassembled
  };

  Slot* slot_for(uint32_t frame_id) noexcept;
  ReceiveStatus complete(Slot& slot) noexcept;
  [[nodiscard]] bool already_delivered(uint32_t frame_id) const noexcept;

  ReceiverOptions options_;
  std::vector<Slot> slots_;
  std::vector<uint8_t> cls_;
  std::vector<float> height_;
  std::vector<float> confidence_;
  GridFrame frame_;
  ReceiverCounters counters_;
  bool delivered_any_ = false;
  uint32_t newest_delivered_ = 0;
  uint64_t recent_mask_ = 0;  // bit k = frame newest_delivered_ - k was delivered
};

}  // namespace drivable::pipeline::output
