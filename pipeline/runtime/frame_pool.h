// The frames of one sensor, allocated and touched once at start-up, and the ring through which they come back.
// A frame is always in exactly one place: the free ring, the assembler, a pipeline ring, or a stage thread.
// Producer of the free ring = the output thread (release), consumer = the ingest thread (acquire).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <boost/lockfree/spsc_queue.hpp>

#include "config/config.h"
#include "pipeline/stages/stage.h"

namespace drivable::pipeline::runtime {

// A handle ring of fixed capacity (boost::lockfree::spsc_queue sized at construction; push/pop never allocate).
using FrameRing = boost::lockfree::spsc_queue<Frame*>;

struct ImageShape {
  int rows = 0;
  int cols = 0;
  int layers = 1;
};

class FramePool {
 public:
  // Setup: allocates `count` frames sized for `config` and `shape` and writes every byte once, so that no page
  // fault happens on the hot path. Throws std::invalid_argument when count < 1.
  FramePool(const config::Config& config, ImageShape shape, int count, uint32_t sensor_id);
  FramePool(const FramePool&) = delete;
  FramePool& operator=(const FramePool&) = delete;

  // Ingest side. nullptr when every frame is in use.
  [[nodiscard]] Frame* acquire() noexcept;
  // Output side (or whoever holds the frame last). False only if the frame is not one of this pool's (a bug).
  bool release(Frame* frame) noexcept;

  [[nodiscard]] std::size_t size() const noexcept { return frames_.size(); }
  [[nodiscard]] std::size_t available() const noexcept { return free_.read_available(); }
  [[nodiscard]] bool owns(const Frame* frame) const noexcept;
  // The frame holding `scan` (the assembler keeps up to two scans open at once), nullptr if none of this pool's.
  [[nodiscard]] Frame* frame_of(const drivers::Scan* scan) const noexcept;
  [[nodiscard]] uint32_t sensor_id() const noexcept { return sensor_id_; }
  [[nodiscard]] const ImageShape& shape() const noexcept { return shape_; }

 private:
  std::vector<std::unique_ptr<Frame>> frames_;
  FrameRing free_;
  ImageShape shape_;
  uint32_t sensor_id_ = 0;
};

}  // namespace drivable::pipeline::runtime
