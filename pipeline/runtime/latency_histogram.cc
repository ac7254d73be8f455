#include "pipeline/runtime/latency_histogram.h"

#include <algorithm>
#include <bit>
#include <cmath>

namespace drivable::pipeline::runtime {

static_assert(std::atomic<uint64_t>::is_always_lock_free && std::atomic<int64_t>::is_always_lock_free,
              "the hot path relies on lock-free 64-bit atomics");

std::size_t histogram_index(int64_t ns) noexcept {
  const auto v = static_cast<uint64_t>(std::clamp<int64_t>(ns, 0, kHistogramMaxNs));
  if (v < static_cast<uint64_t>(2 * kHistogramSub)) return static_cast<std::size_t>(v);
  const int top = std::bit_width(v) - 1;  // floor(log2 v) >= 8
  const int shift = top - kHistogramSubBits;
  return static_cast<std::size_t>(shift) * kHistogramSub + static_cast<std::size_t>(v >> shift);
}

int64_t histogram_bucket_lower(std::size_t index) noexcept {
  const auto i = static_cast<int64_t>(index);
  if (i < 2 * kHistogramSub) return i;
  const int64_t shift = i / kHistogramSub - 1;
  const int64_t sub = i - shift * kHistogramSub;
  return sub << shift;
}

int64_t histogram_bucket_width(std::size_t index) noexcept {
  const auto i = static_cast<int64_t>(index);
  if (i < 2 * kHistogramSub) return 1;
  return int64_t{1} << (i / kHistogramSub - 1);
}

int64_t HistogramSnapshot::percentile_ns(double q) const noexcept {
  if (count == 0) return 0;
  if (q >= 100.0) return max_ns;
  const double clamped = std::clamp(q, 0.0, 100.0);
  const auto rank = std::max<uint64_t>(1, static_cast<uint64_t>(std::ceil(clamped / 100.0 * static_cast<double>(count))));
  uint64_t seen = 0;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    seen += counts[i];
    if (seen >= rank) {
      const int64_t mid = histogram_bucket_lower(i) + (histogram_bucket_width(i) - 1) / 2;
      return std::clamp(mid, min_ns, max_ns);
    }
  }
  return max_ns;
}

void HistogramSnapshot::merge(const HistogramSnapshot& other) noexcept {
  if (other.count == 0) return;
  for (std::size_t i = 0; i < counts.size(); ++i) counts[i] += other.counts[i];
  min_ns = count == 0 ? other.min_ns : std::min(min_ns, other.min_ns);
  max_ns = std::max(max_ns, other.max_ns);
  count += other.count;
  saturated += other.saturated;
  sum_ns += other.sum_ns;
}

LatencyHistogram::LatencyHistogram() noexcept {
  for (auto& c : counts_) c.store(0, std::memory_order_relaxed);
}

void LatencyHistogram::record(int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  if (ns > kHistogramMaxNs) {
    saturated_.fetch_add(1, std::memory_order_relaxed);
    ns = kHistogramMaxNs;
  }
  counts_[histogram_index(ns)].fetch_add(1, std::memory_order_relaxed);
  sum_ns_.fetch_add(static_cast<uint64_t>(ns), std::memory_order_relaxed);
  int64_t lo = min_ns_.load(std::memory_order_relaxed);
  while (ns < lo && !min_ns_.compare_exchange_weak(lo, ns, std::memory_order_relaxed)) {
  }
  int64_t hi = max_ns_.load(std::memory_order_relaxed);
  while (ns > hi && !max_ns_.compare_exchange_weak(hi, ns, std::memory_order_relaxed)) {
  }
  count_.fetch_add(1, std::memory_order_relaxed);
}

HistogramSnapshot LatencyHistogram::snapshot() const noexcept {
  HistogramSnapshot s;
  uint64_t total = 0;
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    s.counts[i] = counts_[i].load(std::memory_order_relaxed);
    total += s.counts[i];
  }
  // The count is the sum of the buckets copied, so percentiles agree with the buckets even while a writer runs.
  s.count = total;
  s.saturated = saturated_.load(std::memory_order_relaxed);
  s.max_ns = max_ns_.load(std::memory_order_relaxed);
  s.min_ns = s.count == 0 ? 0 : std::min(min_ns_.load(std::memory_order_relaxed), s.max_ns);
  s.sum_ns = static_cast<double>(sum_ns_.load(std::memory_order_relaxed));
  return s;
}

void LatencyHistogram::reset() noexcept {
  for (auto& c : counts_) c.store(0, std::memory_order_relaxed);
  count_.store(0, std::memory_order_relaxed);
  saturated_.store(0, std::memory_order_relaxed);
  min_ns_.store(INT64_MAX, std::memory_order_relaxed);
  max_ns_.store(0, std::memory_order_relaxed);
  sum_ns_.store(0, std::memory_order_relaxed);
}

}  // namespace drivable::pipeline::runtime
