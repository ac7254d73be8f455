// Test helper: a ScanSink over a fixed pool of frames that keeps every published scan (frames are not reused
// unless recycle() is called), so tests can look at each rotation after the stream ends.
#pragma once

#include <deque>
#include <vector>

#include "drivers/common/scan_assembler.h"

namespace drivable::drivers::testing {

class PoolSink final : public ScanSink {
 public:
  PoolSink(const ImageGeometry& g, int frames) {
    for (int i = 0; i < frames; ++i) {
      frames_.emplace_back();
      frames_.back().image.allocate(g.rows, g.cols, g.layers);
    }
    for (auto& f : frames_) free_.push_back(&f);
    published.reserve(static_cast<std::size_t>(frames) + 16);
  }
  Scan* acquire() noexcept override {
    if (free_.empty()) return nullptr;
    Scan* s = free_.back();
    free_.pop_back();
    return s;
  }
  void publish(Scan& scan) noexcept override {
    published.push_back(&scan);
    if (on_publish) on_publish(scan);
  }
  // Gives a published frame back to the pool (for long streams with few frames).
  void recycle(Scan* s) { free_.push_back(s); }

  std::vector<Scan*> published;
  void (*on_publish)(Scan&) = nullptr;

 private:
  std::deque<Scan> frames_;
  std::vector<Scan*> free_;
};

}  // namespace drivable::drivers::testing
