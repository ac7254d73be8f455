// Test helper: the frame pool behind the ScanSinks of decoder tests, benchmarks and fuzz targets. A fixed number of
// frames shaped for one ImageGeometry; acquire() hands out a free one (nullptr when all are out, so the assembler
// drops that rotation as it would in the daemon), and the derived sink's publish() decides what to look at and
// whether to give the frame back with release(). The next frame is the one given back last; the assembler resets
// the header and range_m of every frame it takes (the other pixel buffers keep what an earlier scan left where
// there is no return, alike for two sinks fed alike).
#pragma once

#include <deque>
#include <vector>

#include "drivers/common/scan_assembler.h"

namespace drivable::test {

class PooledScanSink : public drivers::ScanSink {
 public:
  PooledScanSink(const drivers::ImageGeometry& g, int frames) {
    free_.reserve(static_cast<std::size_t>(frames));  // release() then never allocates
    for (int i = 0; i < frames; ++i) {
      frames_.emplace_back();
      frames_.back().image.allocate(g.rows, g.cols, g.layers);
      free_.push_back(&frames_.back());
    }
  }
  drivers::Scan* acquire() noexcept final {
    if (free_.empty()) return nullptr;
    drivers::Scan* s = free_.back();
    free_.pop_back();
    return s;
  }

 protected:
  // Gives a published frame back to the pool (frames live as long as the sink).
  void release(drivers::Scan& s) noexcept { free_.push_back(&s); }

 private:
  std::deque<drivers::Scan> frames_;  // a deque: frames never move, the assembler holds pointers to them
  std::vector<drivers::Scan*> free_;
};

}  // namespace drivable::test
