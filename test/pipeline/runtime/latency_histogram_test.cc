// The log-linear histogram: bucket layout, precision bound, percentiles against distributions with known
// quantiles, saturation, merging, and concurrent recording.
#include <cmath>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "pipeline/runtime/latency_histogram.h"

namespace drivable::pipeline::runtime {
namespace {

TEST(HistogramBuckets, CoverEveryValueOnceAndStayWithinOnePercent) {
  // Every value maps to a bucket that contains it; consecutive buckets tile the range without gaps.
  for (std::size_t i = 1; i < kHistogramBuckets; ++i) {
    EXPECT_EQ(histogram_bucket_lower(i), histogram_bucket_lower(i - 1) + histogram_bucket_width(i - 1)) << i;
  }
  std::mt19937_64 rng(1);
  for (int k = 0; k < 200000; ++k) {
    const int64_t v = static_cast<int64_t>(rng() % static_cast<uint64_t>(kHistogramMaxNs));
    const std::size_t i = histogram_index(v);
    ASSERT_LT(i, kHistogramBuckets);
    ASSERT_GE(v, histogram_bucket_lower(i));
    ASSERT_LT(v, histogram_bucket_lower(i) + histogram_bucket_width(i));
    if (v >= 1000) {
      ASSERT_LE(static_cast<double>(histogram_bucket_width(i)) / static_cast<double>(v), 0.01);
    }
  }
  EXPECT_LT(histogram_index(kHistogramMaxNs), kHistogramBuckets);
  EXPECT_EQ(histogram_index(-5), 0u);
}

TEST(HistogramPercentiles, UniformDistribution) {
  LatencyHistogram h;
  // 1 us .. 10 ms uniformly, in 1 us steps: the q-th percentile is q% of 10 ms.
  for (int64_t us = 1; us <= 10000; ++us) h.record(us * 1000);
  const auto s = h.snapshot();
  EXPECT_EQ(s.count, 10000u);
  EXPECT_EQ(s.min_ns, 1000);
  EXPECT_EQ(s.max_ns, 10'000'000);
  for (const double q : {10.0, 50.0, 90.0, 99.0, 99.9}) {
    const double expected = q / 100.0 * 10'000'000.0;
    EXPECT_NEAR(static_cast<double>(s.percentile_ns(q)), expected, expected * 0.01) << q;
  }
  EXPECT_EQ(s.percentile_ns(100), s.max_ns);
  EXPECT_NEAR(s.mean_ns(), 5'000'500.0, 1.0);
}

TEST(HistogramPercentiles, ExponentialDistribution) {
  // Exponential with mean 2 ms: quantile(q) = -mean * ln(1 - q). 200k samples keep the sampling error < 1 %
  // up to p99; the histogram adds at most 0.4 %.
  LatencyHistogram h;
  std::mt19937_64 rng(7);
  std::exponential_distribution<double> e(1.0 / 2'000'000.0);
  for (int k = 0; k < 200000; ++k) h.record(static_cast<int64_t>(e(rng)));
  const auto s = h.snapshot();
  for (const double q : {50.0, 90.0, 99.0}) {
    const double expected = -2'000'000.0 * std::log(1.0 - q / 100.0);
    EXPECT_NEAR(static_cast<double>(s.percentile_ns(q)), expected, expected * 0.02) << q;
  }
}

TEST(HistogramPercentiles, TwoPointDistributionPicksTheRightMode) {
  LatencyHistogram h;
  for (int k = 0; k < 990; ++k) h.record(50'000);      // 50 us
  for (int k = 0; k < 10; ++k) h.record(20'000'000);   // 20 ms
  const auto s = h.snapshot();
  EXPECT_NEAR(static_cast<double>(s.percentile_ns(99)), 50'000.0, 500.0);
  EXPECT_NEAR(static_cast<double>(s.percentile_ns(99.5)), 20'000'000.0, 200'000.0);
}

TEST(Histogram, SaturatesAtTenSeconds) {
  LatencyHistogram h;
  h.record(60'000'000'000);
  const auto s = h.snapshot();
  EXPECT_EQ(s.saturated, 1u);
  EXPECT_EQ(s.max_ns, kHistogramMaxNs);
}

TEST(Histogram, EmptyReportsZero) {
  LatencyHistogram h;
  const auto s = h.snapshot();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.percentile_ns(50), 0);
  EXPECT_EQ(s.min_ns, 0);
}

TEST(Histogram, MergeAddsCounts) {
  LatencyHistogram a, b;
  for (int k = 1; k <= 100; ++k) a.record(k * 1000);
  for (int k = 101; k <= 200; ++k) b.record(k * 1000);
  auto s = a.snapshot();
  s.merge(b.snapshot());
  EXPECT_EQ(s.count, 200u);
  EXPECT_EQ(s.min_ns, 1000);
  EXPECT_EQ(s.max_ns, 200'000);
  EXPECT_NEAR(static_cast<double>(s.percentile_ns(50)), 100'000.0, 1000.0);
}

TEST(Histogram, ConcurrentWritersLoseNothing) {
  LatencyHistogram h;
  std::thread t1([&] { for (int k = 0; k < 100000; ++k) h.record(1000 + k % 5000); });
  std::thread t2([&] { for (int k = 0; k < 100000; ++k) h.record(7000 + k % 3000); });
  // A reader snapshotting while the writers run sees a self-consistent histogram.
  for (int k = 0; k < 20; ++k) {
    const auto s = h.snapshot();
    if (s.count > 0) {
      EXPECT_LE(s.percentile_ns(50), s.max_ns);
    }
  }
  t1.join();
  t2.join();
  EXPECT_EQ(h.snapshot().count, 200000u);
  EXPECT_EQ(h.snapshot().max_ns, 9999);
}

}  // namespace
}  // namespace drivable::pipeline::runtime
