// Test helper: a ScanSink over a fixed pool of frames that keeps every published scan (frames are not reused
// unless recycle() is called), so tests can look at each rotation after the stream ends.
#pragma once

#include <vector>

#include "drivers/common/scan_assembler.h"
#include "test/support/scan_frame_pool.h"

namespace drivable::drivers::testing {

class PoolSink final : public test::PooledScanSink {
 public:
  PoolSink(const ImageGeometry& g, int frames) : PooledScanSink(g, frames) {
    published.reserve(static_cast<std::size_t>(frames) + 16);
  }
  void publish(Scan& scan) noexcept override {
    published.push_back(&scan);
    if (on_publish) on_publish(scan);
  }
  // Gives a published frame back to the pool (for long streams with few frames).
  void recycle(Scan* s) { release(*s); }

  std::vector<Scan*> published;
  void (*on_publish)(Scan&) = nullptr;
};

}  // namespace drivable::drivers::testing
