// Wakes a consumer thread when its ring has work, without a lock: a sequence number the producer bumps and the
// consumer sleeps on with a futex and a timeout (so every thread can check its stop flag and heartbeat).
// ring() costs one atomic increment, plus a FUTEX_WAKE syscall only while the consumer is actually asleep.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace drivable::pipeline::runtime {

class Doorbell {
 public:
  // The value to pass to wait(): read it BEFORE checking the ring, so a ring() in between is not lost.
  [[nodiscard]] uint32_t seen() const noexcept { return seq_.load(std::memory_order_acquire); }
  void ring() noexcept;
  // Returns when the sequence differs from `seen`, after `timeout`, or spuriously.
  void wait(uint32_t seen, std::chrono::nanoseconds timeout) noexcept;

 private:
  alignas(64) std::atomic<uint32_t> seq_{0};
  std::atomic<uint32_t> sleepers_{0};
};

// CLOCK_MONOTONIC in ns (vDSO, no syscall): the clock of every latency measurement.
[[nodiscard]] int64_t monotonic_ns() noexcept;
// CLOCK_REALTIME in ns.
[[nodiscard]] int64_t realtime_ns() noexcept;

}  // namespace drivable::pipeline::runtime
