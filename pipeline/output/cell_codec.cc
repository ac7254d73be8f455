#include "pipeline/output/cell_codec.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace drivable::pipeline::output {
namespace {

// Run token: symbol in the top 3 bits, length code in the low 5.
constexpr uint8_t kSymbolCopyAbove = 4;
constexpr uint32_t kShortRunMax = 31;  // length codes 0..30 = runs of 1..31; code 31 = varint of (length - 32)
constexpr uint8_t kLongRunCode = 31;
constexpr int16_t kNoHeight = std::numeric_limits<int16_t>::min();
constexpr uint8_t kUnknown = 0;

uint8_t sanitise(uint8_t c) noexcept { return c > 3 ? kUnknown : c; }

// Writes a LEB128 varint; returns bytes written or 0 when it does not fit.
std::size_t put_varint(uint32_t v, uint8_t* out, std::size_t room) noexcept {
  std::size_t n = 0;
  do {
    if (n == room) return 0;
    uint8_t b = static_cast<uint8_t>(v & 0x7Fu);
    v >>= 7;
    if (v != 0) b |= 0x80u;
    out[n++] = b;
  } while (v != 0);
  return n;
}

// Reads a LEB128 varint of at most 5 bytes fitting 32 bits; false on truncation or overflow.
bool get_varint(std::span<const uint8_t> in, std::size_t& pos, uint32_t& v) noexcept {
  v = 0;
  for (int shift = 0; shift < 35; shift += 7) {
    if (pos >= in.size()) return false;
    const uint8_t b = in[pos++];
    if (shift == 28 && (b & 0x70u) != 0) return false;
    v |= static_cast<uint32_t>(b & 0x7Fu) << shift;
    if ((b & 0x80u) == 0) return true;
  }
  return false;
}

std::size_t put_run(uint8_t symbol, uint32_t length, uint8_t* out, std::size_t room) noexcept {
  if (room == 0) return 0;
  if (length <= kShortRunMax) {
    out[0] = static_cast<uint8_t>((symbol << 5) | (length - 1));
    return 1;
  }
  out[0] = static_cast<uint8_t>((symbol << 5) | kLongRunCode);
  const std::size_t v = put_varint(length - (kShortRunMax + 1), out + 1, room - 1);
  return v == 0 ? 0 : v + 1;
}

uint32_t zigzag(int32_t v) noexcept { return (static_cast<uint32_t>(v) << 1) ^ static_cast<uint32_t>(v >> 31); }
int32_t unzigzag(uint32_t v) noexcept { return static_cast<int32_t>(v >> 1) ^ -static_cast<int32_t>(v & 1u); }

int16_t quantise_height(float h) noexcept {
  if (!std::isfinite(h)) return kNoHeight;
  const float cm = std::round(h * 100.0f);
  return static_cast<int16_t>(std::clamp(cm, -32767.0f, 32767.0f));
}

}  // namespace

std::size_t encode_classes_packed2(std::span<const uint8_t> cls, std::span<uint8_t> out) noexcept {
  const std::size_t bytes = packed2_bytes(cls.size());
  if (out.size() < bytes) return 0;
  std::fill_n(out.begin(), bytes, uint8_t{0});
  for (std::size_t i = 0; i < cls.size(); ++i) {
    out[i / 4] = static_cast<uint8_t>(out[i / 4] | (sanitise(cls[i]) << (2 * (i % 4))));
  }
  return bytes;
}

std::size_t encode_classes_run(std::span<const uint8_t> cls, int cols, std::span<uint8_t> out) noexcept {
  const std::size_t n = cls.size();
  const auto w = static_cast<std::size_t>(cols > 0 ? cols : 0);
  std::size_t pos = 0;
  std::size_t i = 0;
  // Greedy: the longer of the literal run and the copy-above run at i. Each step scans at most twice what it
  // consumes, so the pass is linear in the cell count.
  while (i < n) {
    const uint8_t c = sanitise(cls[i]);
    std::size_t lit = 1;
    while (i + lit < n && sanitise(cls[i + lit]) == c) ++lit;
    std::size_t above = 0;
    if (w > 0 && i >= w) {
      while (i + above < n && sanitise(cls[i + above]) == sanitise(cls[i + above - w])) ++above;
    }
    const bool copy = above > lit;
    const std::size_t len = copy ? above : lit;
    const std::size_t k =
        put_run(copy ? kSymbolCopyAbove : c, static_cast<uint32_t>(len), out.data() + pos, out.size() - pos);
    if (k == 0) return 0;
    pos += k;
    i += len;
  }
  return pos;
}

bool decode_classes_packed2(std::span<const uint8_t> in, std::span<uint8_t> out) noexcept {
  if (in.size() != packed2_bytes(out.size())) return false;
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = static_cast<uint8_t>((in[i / 4] >> (2 * (i % 4))) & 3u);
  return true;
}

bool decode_classes_run(std::span<const uint8_t> in, int cols, std::span<uint8_t> out) noexcept {
  if (cols <= 0) return false;
  const auto w = static_cast<std::size_t>(cols);
  const std::size_t n = out.size();
  std::size_t pos = 0;
  std::size_t i = 0;
  while (pos < in.size()) {
    const uint8_t t = in[pos++];
    const uint8_t symbol = static_cast<uint8_t>(t >> 5);
    const uint8_t code = static_cast<uint8_t>(t & 0x1Fu);
    uint64_t len = code + 1u;
    if (code == kLongRunCode) {
      uint32_t extra = 0;
      if (!get_varint(in, pos, extra)) return false;
      len = uint64_t{extra} + kShortRunMax + 1;
    }
    if (len > n - i) return false;
    if (symbol < 4) {
      std::fill_n(out.begin() + static_cast<std::ptrdiff_t>(i), len, symbol);
    } else if (symbol == kSymbolCopyAbove) {
      if (i < w) return false;
      for (std::size_t k = 0; k < len; ++k) out[i + k] = out[i + k - w];
    } else {
      return false;
    }
    i += static_cast<std::size_t>(len);
  }
  return i == n;
}

std::size_t encode_heights(std::span<const uint8_t> cls, std::span<const float> height_m, std::span<uint8_t> out) noexcept {
  const std::size_t n = std::min(cls.size(), height_m.size());
  std::size_t pos = 0;
  int32_t prev = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (sanitise(cls[i]) == kUnknown) continue;
    const int32_t q = quantise_height(height_m[i]);
    const std::size_t k = put_varint(zigzag(q - prev), out.data() + pos, out.size() - pos);
    if (k == 0) return 0;
    pos += k;
    prev = q;
  }
  return pos;
}

bool decode_heights(std::span<const uint8_t> in, std::span<const uint8_t> cls, std::span<float> height_m) noexcept {
  if (height_m.size() != cls.size()) return false;
  std::size_t pos = 0;
  int32_t prev = 0;
  for (std::size_t i = 0; i < cls.size(); ++i) {
    if (cls[i] == kUnknown) {
      height_m[i] = std::numeric_limits<float>::quiet_NaN();
      continue;
    }
    uint32_t z = 0;
    if (!get_varint(in, pos, z)) return false;
    const int64_t q = int64_t{prev} + unzigzag(z);
    if (q < std::numeric_limits<int16_t>::min() || q > std::numeric_limits<int16_t>::max()) return false;
    prev = static_cast<int32_t>(q);
    height_m[i] = prev == kNoHeight ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(prev) / 100.0f;
  }
  return pos == in.size();
}

std::size_t encode_confidence(std::span<const uint8_t> cls, std::span<const float> confidence,
                              std::span<uint8_t> out) noexcept {
  const std::size_t n = std::min(cls.size(), confidence.size());
  std::size_t pos = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (sanitise(cls[i]) == kUnknown) continue;
    if (pos == out.size()) return 0;
    const float p = std::isfinite(confidence[i]) ? std::clamp(confidence[i], 0.0f, 1.0f) : 0.0f;
    out[pos++] = static_cast<uint8_t>(std::lround(p * 255.0f));
  }
  return pos;
}

bool decode_confidence(std::span<const uint8_t> in, std::span<const uint8_t> cls, std::span<float> confidence) noexcept {
  if (confidence.size() != cls.size()) return false;
  std::size_t pos = 0;
  for (std::size_t i = 0; i < cls.size(); ++i) {
    if (cls[i] == kUnknown) {
      confidence[i] = 0.0f;
      continue;
    }
    if (pos >= in.size()) return false;
    confidence[i] = static_cast<float>(in[pos++]) / 255.0f;
  }
  return pos == in.size();
}

}  // namespace drivable::pipeline::output
