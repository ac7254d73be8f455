// Paces a capture replay: as fast as possible, or at the recorded pace scaled by a speed factor (x2 = twice as
// fast). The first packet anchors capture time to the host's monotonic clock; each later packet is released when
// the host has advanced by (capture time - anchor) / speed. Capture time that runs backwards releases at once;
// a gap longer than max_gap is shortened to max_gap (re-anchoring), so a recording with a pause does not stall.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace drivable::drivers {

// The host clock the pacer reads and sleeps on; tests substitute a fake one.
class PacingClock {
 public:
  virtual ~PacingClock() = default;
  [[nodiscard]] virtual int64_t now_ns() noexcept = 0;           // monotonic, ns
  virtual void sleep_until_ns(int64_t monotonic_ns) noexcept = 0;  // may return early (signal)
};

// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME).
class MonotonicClock final : public PacingClock {
 public:
  [[nodiscard]] int64_t now_ns() noexcept override;
  void sleep_until_ns(int64_t monotonic_ns) noexcept override;
};

struct ReplayOptions {
  double speed = 0.0;  // 0 (or less) = as fast as possible; 1 = recorded pace; 2 = twice as fast
  std::chrono::nanoseconds max_gap = std::chrono::seconds(2);  // capture-time gap cap (before scaling)
  std::chrono::nanoseconds stop_poll = std::chrono::milliseconds(50);  // longest single sleep: stop-flag latency
};

class ReplayClock {
 public:
  explicit ReplayClock(const ReplayOptions& options, PacingClock* clock = nullptr);  // nullptr: MonotonicClock

  // Waits until the packet stamped `capture_ns` is due. Returns false, without waiting further, when `stop`
  // becomes true. Returns at once when pacing is off.
  bool wait_for(int64_t capture_ns, const std::atomic<bool>* stop = nullptr) noexcept;
  // Host monotonic time at which `capture_ns` is due, given the current anchor (after the first wait_for).
  [[nodiscard]] int64_t due_ns(int64_t capture_ns) const noexcept;
  [[nodiscard]] bool paced() const noexcept { return options_.speed > 0.0; }
  [[nodiscard]] uint64_t gaps_shortened() const noexcept { return gaps_shortened_; }
  // Forget the anchor (after a seek or a loop back to the start of the file).
  void reset() noexcept { anchored_ = false; }

 private:
  ReplayOptions options_;
  MonotonicClock own_clock_;
  PacingClock* clock_;
  bool anchored_ = false;
  int64_t anchor_capture_ns_ = 0;
  int64_t anchor_host_ns_ = 0;
  int64_t last_capture_ns_ = 0;
  uint64_t gaps_shortened_ = 0;
};

}  // namespace drivable::drivers
