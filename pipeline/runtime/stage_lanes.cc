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
    : stages_(stages), lane_(lane), options_(options), samples_(stages.size()) {
  const int road = index_of(stages_, "road");
  const int reachable = index_of(stages_, "reachable");
  // Only the pair the data flow allows (see stage_lanes.h): anything else runs in order.
  if (road >= 0 && reachable == road + 1) {
    road_ = road;
    reachable_ = reachable;
  }
}

LaneRunner::Mark LaneRunner::mark(Measure measure) noexcept {
  Mark m;
  if (measure == Measure::kNone) return m;
  m.wall_ns = monotonic_ns();
  if (measure == Measure::kUsage) m.usage = ThreadUsage::now();
  return m;
}

StageSample LaneRunner::between(const Mark& from, const Mark& to) noexcept {
  const ThreadUsage used = to.usage - from.usage;
  return StageSample{to.wall_ns - from.wall_ns, used.cpu_ns, used.involuntary_switches};
}

LaneRunner::Mark LaneRunner::run_serial(std::size_t begin, std::size_t end, Frame& frame, Mark at) noexcept {
  for (std::size_t k = begin; k < end; ++k) {
    stages_[k]->process(frame);
    const Mark next = mark(measure_);
    samples_[k] = between(at, next);
    at = next;
  }
  return at;
}

void LaneRunner::run_on_lane(void* self) noexcept {
  auto& r = *static_cast<LaneRunner*>(self);
  const Mark start = mark(r.measure_);
  r.stages_[static_cast<std::size_t>(r.reachable_)]->process(*r.lane_frame_);
  r.lane_sample_ = between(start, mark(r.measure_));
  if (r.measure_ != Measure::kUsage) return;
  const int64_t delay = thread_run_delay_ns();
  r.lane_delay_ = delay - (r.lane_delay_mark_ < 0 ? delay : r.lane_delay_mark_);
  r.lane_delay_mark_ = delay;
}

ChainSample LaneRunner::run_all(Frame& frame) noexcept {
  const bool usage = measure_ == Measure::kUsage;
  const int64_t delay_start = usage ? thread_run_delay_ns() : 0;
  const Mark start = mark(measure_);
  const auto whole = [&](const Mark& end, const ChainSample& lane) {
    if (!usage) return ChainSample{};
    return ChainSample{between(start, end).involuntary_switches + lane.involuntary_switches,
                       thread_run_delay_ns() - delay_start + lane.run_delay_ns};
  };
  const auto& b = frame.perception;
  const bool fork = forks() && b.image_rows == options_.image_rows && b.image_cols == options_.image_cols;
  if (!fork) return whole(run_serial(0, stages_.size(), frame, start), ChainSample{});
  const auto road = static_cast<std::size_t>(road_), reachable = static_cast<std::size_t>(reachable_);
  const Mark forked = run_serial(0, road, frame, start);
  lane_frame_ = &frame;
  lane_->post(LaneTask{&LaneRunner::run_on_lane, this});
  stages_[road]->process(frame);
  samples_[road] = between(forked, mark(measure_));
  lane_->wait();
  samples_[reachable] = lane_sample_;
  // The wait for the lane belongs to no stage; it starts the next stage's interval only in wall time, so the
  // stages after the join are measured from a fresh mark.
  const Mark end = run_serial(reachable + 1, stages_.size(), frame, mark(measure_));
  return whole(end, ChainSample{lane_sample_.involuntary_switches, lane_delay_});
}

void LaneRunner::run(Frame& frame, std::span<int64_t> stage_ns) noexcept {
  measure_ = stage_ns.size() >= stages_.size() && !stages_.empty() ? Measure::kWall : Measure::kNone;
  (void)run_all(frame);
  if (measure_ == Measure::kNone) return;
  for (std::size_t k = 0; k < stages_.size(); ++k) stage_ns[k] = samples_[k].wall_ns;
}

ChainSample LaneRunner::run_measured(Frame& frame, std::span<StageSample> samples) noexcept {
  measure_ = samples.size() >= stages_.size() && !stages_.empty() ? Measure::kUsage : Measure::kNone;
  const ChainSample whole = run_all(frame);
  if (measure_ == Measure::kNone) return whole;
  for (std::size_t k = 0; k < stages_.size(); ++k) samples[k] = samples_[k];
  return whole;
}

}  // namespace drivable::pipeline::runtime
