// Cell coding and CRC of the grid stream: round trips on structured and random grids, and rejection of
// malformed sections.
#include <cmath>
#include <random>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "pipeline/output/cell_codec.h"
#include "pipeline/output/crc32c.h"

namespace drivable::pipeline::output {
namespace {

std::span<const uint8_t> bytes_of(std::string_view s) {
  return {reinterpret_cast<const uint8_t*>(s.data()), s.size()};
}

TEST(Crc32c, MatchesTheCatalogueCheckValue) {
  // CRC-32C "check" value for the ASCII digits 1..9 (Williams' CRC catalogue, RFC 3720 appendix B.4).
  EXPECT_EQ(crc32c(bytes_of("123456789")), 0xE3069283u);
  EXPECT_EQ(crc32c({}), 0u);
}

TEST(Crc32c, ChainsAcrossSplits) {
  const std::string_view text = "the quick brown fox jumps over the lazy dog, 0123456789";
  const uint32_t whole = crc32c(bytes_of(text));
  for (std::size_t cut = 0; cut <= text.size(); ++cut) {
    EXPECT_EQ(crc32c(bytes_of(text.substr(cut)), crc32c(bytes_of(text.substr(0, cut)))), whole) << cut;
  }
}

std::vector<uint8_t> random_classes(std::size_t n, uint32_t seed, double p_change) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<uint8_t> cls(n);
  uint8_t v = 0;
  for (auto& c : cls) {
    if (u(rng) < p_change) v = static_cast<uint8_t>(rng() % 4);
    c = v;
  }
  return cls;
}

class ClassRoundTrip : public ::testing::TestWithParam<double> {};

TEST_P(ClassRoundTrip, RunAndPacked2) {
  const int rows = 37, cols = 53;
  const auto cls = random_classes(static_cast<std::size_t>(rows * cols), 7, GetParam());
  std::vector<uint8_t> buf(cls.size() * 2 + 16);
  std::vector<uint8_t> back(cls.size());

  const std::size_t n = encode_classes_run(cls, cols, buf);
  ASSERT_GT(n, 0u);
  ASSERT_TRUE(decode_classes_run(std::span(buf.data(), n), cols, back));
  EXPECT_EQ(back, cls);

  const std::size_t p = encode_classes_packed2(cls, buf);
  EXPECT_EQ(p, packed2_bytes(cls.size()));
  std::fill(back.begin(), back.end(), uint8_t{9});
  ASSERT_TRUE(decode_classes_packed2(std::span(buf.data(), p), back));
  EXPECT_EQ(back, cls);
}

INSTANTIATE_TEST_SUITE_P(ChangeRates, ClassRoundTrip, ::testing::Values(0.0, 0.001, 0.05, 0.5, 1.0));

TEST(ClassRun, IdenticalRowsCostAlmostNothing) {
  // Rows identical to the one above are one copy-above run after the first row.
  const int rows = 200, cols = 300;
  std::vector<uint8_t> cls(static_cast<std::size_t>(rows * cols));
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) cls[static_cast<std::size_t>(r * cols + c)] = static_cast<uint8_t>((c / 17) % 4);
  std::vector<uint8_t> buf(cls.size());
  const std::size_t n = encode_classes_run(cls, cols, buf);
  EXPECT_GT(n, 0u);
  EXPECT_LT(n, 40u);  // ~18 literal runs in row 0 plus one long copy run
}

TEST(ClassRun, ReportsAFullBuffer) {
  const auto cls = random_classes(1000, 3, 1.0);
  std::vector<uint8_t> buf(10);
  EXPECT_EQ(encode_classes_run(cls, 100, buf), 0u);
}

TEST(ClassRun, RejectsMalformedInput) {
  std::vector<uint8_t> out(20);  // 4 rows of 5
  // A copy-above run in the first row.
  const uint8_t copy_first[] = {static_cast<uint8_t>((4 << 5) | 0)};
  EXPECT_FALSE(decode_classes_run(copy_first, 5, out));
  // A run longer than the grid.
  const uint8_t too_long[] = {static_cast<uint8_t>((1 << 5) | 30)};
  EXPECT_FALSE(decode_classes_run(too_long, 5, out));
  // Too short: 19 cells.
  const uint8_t short_run[] = {static_cast<uint8_t>((1 << 5) | 18)};
  EXPECT_FALSE(decode_classes_run(short_run, 5, out));
  // Unknown symbol 5..7.
  const uint8_t bad_symbol[] = {static_cast<uint8_t>((6 << 5) | 19)};
  EXPECT_FALSE(decode_classes_run(bad_symbol, 5, out));
  // Long-run code with a truncated varint.
  const uint8_t truncated[] = {static_cast<uint8_t>((1 << 5) | 31), 0x80};
  EXPECT_FALSE(decode_classes_run(truncated, 5, out));
  // Exactly 20 cells decodes.
  const uint8_t exact[] = {static_cast<uint8_t>((2 << 5) | 4), static_cast<uint8_t>((4 << 5) | 14)};
  EXPECT_TRUE(decode_classes_run(exact, 5, out));
  EXPECT_EQ(out[19], 2);
  // Packed2 with the wrong length.
  const uint8_t packed[4] = {};
  EXPECT_FALSE(decode_classes_packed2(packed, out));
}

TEST(Layers, HeightsRoundTripToTheCentimetre) {
  const auto cls = random_classes(2000, 11, 0.1);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> h(-3.0f, 3.0f);
  std::vector<float> height(cls.size());
  for (std::size_t i = 0; i < height.size(); ++i) height[i] = (i % 97 == 0) ? std::nanf("") : h(rng);
  std::vector<uint8_t> buf(max_height_bytes(cls.size()));
  const std::size_t n = encode_heights(cls, height, buf);
  std::vector<float> back(cls.size());
  ASSERT_TRUE(decode_heights(std::span(buf.data(), n), cls, back));
  for (std::size_t i = 0; i < cls.size(); ++i) {
    if (cls[i] == 0 || std::isnan(height[i])) {
      EXPECT_TRUE(std::isnan(back[i])) << i;
    } else {
      EXPECT_NEAR(back[i], height[i], 0.005f + 1e-6f) << i;
    }
  }
  // One byte fewer is a truncated section.
  EXPECT_FALSE(decode_heights(std::span(buf.data(), n - 1), cls, back));
}

TEST(Layers, ConfidenceRoundTripsToOneStep) {
  const auto cls = random_classes(500, 13, 0.2);
  std::vector<float> conf(cls.size());
  for (std::size_t i = 0; i < conf.size(); ++i) conf[i] = static_cast<float>(i % 101) / 100.0f;
  conf[1] = 7.0f;  // clamped to 1
  std::vector<uint8_t> buf(cls.size());
  const std::size_t n = encode_confidence(cls, conf, buf);
  std::vector<float> back(cls.size());
  ASSERT_TRUE(decode_confidence(std::span(buf.data(), n), cls, back));
  for (std::size_t i = 0; i < cls.size(); ++i) {
    if (cls[i] == 0) continue;
    EXPECT_NEAR(back[i], std::min(conf[i], 1.0f), 0.5f / 255.0f + 1e-6f) << i;
  }
}

}  // namespace
}  // namespace drivable::pipeline::output
