#include "pipeline/runtime/frame_pool.h"

#include <stdexcept>

namespace drivable::pipeline::runtime {

FramePool::FramePool(const config::Config& config, ImageShape shape, int count, uint32_t sensor_id)
    : free_(static_cast<std::size_t>(count > 0 ? count : 1)), shape_(shape), sensor_id_(sensor_id) {
  if (count < 1) throw std::invalid_argument("frame pool needs at least one frame");
  frames_.reserve(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    auto f = std::make_unique<Frame>();
    // allocate() assigns every element (std::vector::assign writes each value), which touches every page.
    f->allocate(config, shape.rows, shape.cols, shape.layers);
    f->scan.sensor_id = sensor_id;
    frames_.push_back(std::move(f));
    if (!free_.push(frames_.back().get())) throw std::logic_error("frame pool ring too small");
  }
}

Frame* FramePool::acquire() noexcept {
  Frame* f = nullptr;
  return free_.pop(f) ? f : nullptr;
}

bool FramePool::owns(const Frame* frame) const noexcept {
  for (const auto& f : frames_) {
    if (f.get() == frame) return true;
  }
  return false;
}

Frame* FramePool::frame_of(const drivers::Scan* scan) const noexcept {
  for (const auto& f : frames_) {
    if (&f->scan == scan) return f.get();
  }
  return nullptr;
}

bool FramePool::release(Frame* frame) noexcept {
  if (frame == nullptr) return false;
  return free_.push(frame);
}

}  // namespace drivable::pipeline::runtime
