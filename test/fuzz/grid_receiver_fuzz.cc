// Fuzz target for the grid-stream receiver library: the input is a sequence of datagrams, each prefixed by its
// length (u16 little-endian). The receiver must never crash, read or write out of bounds, or deliver a frame whose
// decoded sizes disagree with its header.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "pipeline/output/grid_receiver.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace drivable::pipeline::output;
  ReceiverOptions options;
  options.max_frame_bytes = 1 << 16;
  options.max_cells = 1 << 16;
  options.reassembly_slots = 2;
  GridReceiver rx(options);
  std::size_t pos = 0;
  while (pos + 2 <= size) {
    const std::size_t n = static_cast<std::size_t>(data[pos] | (data[pos + 1] << 8));
    pos += 2;
    const std::size_t len = n < size - pos ? n : size - pos;
    if (rx.accept(std::span<const uint8_t>(data + pos, len)) == ReceiveStatus::kFrameComplete) {
      const GridFrame& f = rx.frame();
      if (f.cls.size() != f.header.cells()) std::abort();
      for (const uint8_t c : f.cls) {
        if (c > 3) std::abort();
      }
      if (!f.height_m.empty() && f.height_m.size() != f.cls.size()) std::abort();
      if (!f.confidence.empty() && f.confidence.size() != f.cls.size()) std::abort();
    }
    pos += len;
  }
  rx.flush();
  return 0;
}
