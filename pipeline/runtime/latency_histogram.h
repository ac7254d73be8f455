// A log-linear latency histogram (HdrHistogram's bucket layout, our own code): exact below 256 ns, then 128
// sub-buckets per power of two, so a bucket is at most 1/128 (0.8 %) of its value wide; values are clamped to 10 s.
// record() is lock-free and wait-free (relaxed atomics, one writer expected, any number of readers); snapshot()
// may run at any time on another thread (report on demand) and sees a consistent-enough copy.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace drivable::pipeline::runtime {

inline constexpr int kHistogramSubBits = 7;
inline constexpr int64_t kHistogramSub = int64_t{1} << kHistogramSubBits;  // 128
inline constexpr int64_t kHistogramMaxNs = 10'000'000'000;                  // 10 s
// Index of kHistogramMaxNs (2^33 <= 1e10 < 2^34: shift 26) + 1.
inline constexpr std::size_t kHistogramBuckets = 26 * kHistogramSub + 2 * kHistogramSub;

// Bucket arithmetic, exposed for tests.
[[nodiscard]] std::size_t histogram_index(int64_t ns) noexcept;
[[nodiscard]] int64_t histogram_bucket_lower(std::size_t index) noexcept;
[[nodiscard]] int64_t histogram_bucket_width(std::size_t index) noexcept;

// A copy of a histogram's state for reporting (setup/report code, not hot path).
struct HistogramSnapshot {
  std::array<uint64_t, kHistogramBuckets> counts{};
  uint64_t count = 0;
  uint64_t saturated = 0;  // values above 10 s, recorded as 10 s
  int64_t min_ns = 0;      // 0 when empty
  int64_t max_ns = 0;
  double sum_ns = 0.0;

  // Value at percentile q (0..100): the middle of the bucket holding the rank ceil(q/100 * count), clamped
  // to [min, max]; q >= 100 gives the maximum itself. 0 when empty.
  [[nodiscard]] int64_t percentile_ns(double q) const noexcept;
  [[nodiscard]] double mean_ns() const noexcept { return count == 0 ? 0.0 : sum_ns / static_cast<double>(count); }
  void merge(const HistogramSnapshot& other) noexcept;
};

class LatencyHistogram {
 public:
  LatencyHistogram() noexcept;
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  // Hot path. Negative values count as 0.
  void record(int64_t ns) noexcept;
  [[nodiscard]] HistogramSnapshot snapshot() const noexcept;
  [[nodiscard]] uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  // Not concurrent with record().
  void reset() noexcept;

 private:
  std::array<std::atomic<uint64_t>, kHistogramBuckets> counts_;
  std::atomic<uint64_t> count_{0};
  std::atomic<uint64_t> saturated_{0};
  std::atomic<int64_t> min_ns_{INT64_MAX};
  std::atomic<int64_t> max_ns_{0};
  std::atomic<uint64_t> sum_ns_{0};  // integer ns; 2^64 ns = 584 years of summed latency
};

}  // namespace drivable::pipeline::runtime
