#include "pipeline/runtime/stage_lanes.h"

#include <emmintrin.h>

#include <chrono>


namespace drivable::pipeline::runtime {
namespace {

constexpr auto kIdleWait = std::chrono::milliseconds(100);  // longest sleep of an idle lane: stop latency, heartbeat

int index_of(const StageList& stages, std::string_view name) noexcept {
  for (std::size_t k = 0; k < stages.size(); ++k) {
    if (stages[k]->name() == name) return static_cast<int>(k);
  }
  return -1;
}

}  // namespace

// ----------------------------------------------------------------------------------------------------------------- lane

Lane::Lane() : thread_([this] { loop(); }) {}

Lane::~Lane() { stop(); }

void Lane::stop() noexcept {
  stop_.store(true, std::memory_order_release);
  work_bell_.ring();
  if (thread_.joinable()) thread_.join();
}

void Lane::post(LaneTask task) noexcept {
  task_ = task;
  // Release: the task and whatever the poster wrote before are visible to the worker that sees the new count.
  posted_.store(posted_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  work_bell_.ring();
}

void Lane::wait() noexcept {
  const uint32_t target = posted_.load(std::memory_order_relaxed);
  if (done_.load(std::memory_order_acquire) == target) return;
  const int64_t spin_until = monotonic_ns() + kSpinNs;
  while (monotonic_ns() < spin_until) {
    for (int k = 0; k < 64; ++k) {
      if (done_.load(std::memory_order_acquire) == target) return;
      _mm_pause();
    }
  }
  while (true) {
    const uint32_t seen = done_bell_.seen();
    if (done_.load(std::memory_order_acquire) == target) return;
    done_bell_.wait(seen, kIdleWait);
  }
}

void Lane::loop() noexcept {
  uint32_t handled = 0;
  while (true) {
    beat_.fetch_add(1, std::memory_order_relaxed);
    const uint32_t seen = work_bell_.seen();
    if (posted_.load(std::memory_order_acquire) != handled) {
      task_.run(task_.context);
      ++handled;
      done_.store(handled, std::memory_order_release);
      done_bell_.ring();
      continue;
    }
    if (stop_.load(std::memory_order_acquire)) break;
    work_bell_.wait(seen, kIdleWait);
  }
}

// --------------------------------------------------------------------------------------------------------------- runner

LaneRunner::LaneRunner(StageList& stages, Lane* lane, Options options)
    : stages_(stages), lane_(lane), options_(options) {
  const int road = index_of(stages_, "road");
  const int reachable = index_of(stages_, "reachable");
  // Only the pair the data flow allows (see stage_lanes.h): anything else runs in order.
  if (road >= 0 && reachable == road + 1) {
    road_ = road;
    reachable_ = reachable;
  }
}

void LaneRunner::run_serial(std::size_t begin, std::size_t end, Frame& frame, std::span<int64_t> stage_ns) noexcept {
  int64_t t = stage_ns.empty() ? 0 : monotonic_ns();
  for (std::size_t k = begin; k < end; ++k) {
    stages_[k]->process(frame);
    if (stage_ns.empty()) continue;
    const int64_t t1 = monotonic_ns();
    stage_ns[k] = t1 - t;
    t = t1;
  }
}

void LaneRunner::run_on_lane(void* self) noexcept {
  auto& r = *static_cast<LaneRunner*>(self);
  const int64_t t0 = monotonic_ns();
  r.stages_[static_cast<std::size_t>(r.reachable_)]->process(*r.lane_frame_);
  r.lane_ns_ = monotonic_ns() - t0;
}

void LaneRunner::run(Frame& frame, std::span<int64_t> stage_ns) noexcept {
  const auto& b = frame.perception;
  const bool fork = forks() && b.image_rows == options_.image_rows && b.image_cols == options_.image_cols &&
                    (stage_ns.empty() || stage_ns.size() >= stages_.size());
  if (!fork) {
    run_serial(0, stages_.size(), frame, stage_ns);
    return;
  }
  const auto road = static_cast<std::size_t>(road_), reachable = static_cast<std::size_t>(reachable_);
  run_serial(0, road, frame, stage_ns);
  const int64_t t0 = monotonic_ns();
  lane_frame_ = &frame;
  lane_->post(LaneTask{&LaneRunner::run_on_lane, this});
  stages_[road]->process(frame);
  const int64_t t1 = monotonic_ns();
  lane_->wait();
  if (!stage_ns.empty()) {
    stage_ns[road] = t1 - t0;
    stage_ns[reachable] = lane_ns_;
  }
  run_serial(reachable + 1, stages_.size(), frame, stage_ns);
}

}  // namespace drivable::pipeline::runtime
