#include "drivers/common/replay_clock.h"

#include <time.h>

#include <algorithm>

namespace drivable::drivers {
namespace {
constexpr int64_t kNsPerSecond = 1'000'000'000;
}

int64_t MonotonicClock::now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

void MonotonicClock::sleep_until_ns(int64_t monotonic_ns) noexcept {
  const timespec ts{static_cast<time_t>(monotonic_ns / kNsPerSecond), static_cast<long>(monotonic_ns % kNsPerSecond)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

ReplayClock::ReplayClock(const ReplayOptions& options, PacingClock* clock)
    : options_(options), clock_(clock != nullptr ? clock : &own_clock_) {}

int64_t ReplayClock::due_ns(int64_t capture_ns) const noexcept {
  const double elapsed = static_cast<double>(capture_ns - anchor_capture_ns_) / options_.speed;
  return anchor_host_ns_ + static_cast<int64_t>(std::max(0.0, elapsed));
}

bool ReplayClock::wait_for(int64_t capture_ns, const std::atomic<bool>* stop) noexcept {
  if (!paced()) return stop == nullptr || !stop->load(std::memory_order_relaxed);
  if (!anchored_) {
    anchored_ = true;
    anchor_capture_ns_ = capture_ns;
    anchor_host_ns_ = clock_->now_ns();
    last_capture_ns_ = capture_ns;
    return stop == nullptr || !stop->load(std::memory_order_relaxed);
  }
  const int64_t gap = capture_ns - last_capture_ns_;
  if (gap > options_.max_gap.count()) {
    // Move the anchor so this packet is due max_gap (scaled) after the previous one.
    anchor_capture_ns_ += gap - options_.max_gap.count();
    ++gaps_shortened_;
  }
  if (capture_ns > last_capture_ns_) last_capture_ns_ = capture_ns;
  const int64_t due = due_ns(capture_ns);
  const int64_t slice = std::max<int64_t>(1, options_.stop_poll.count());
  for (;;) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) return false;
    const int64_t now = clock_->now_ns();
    if (now >= due) return true;
    clock_->sleep_until_ns(std::min(due, now + slice));
  }
}

}  // namespace drivable::drivers
