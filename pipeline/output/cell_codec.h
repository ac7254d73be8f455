// Coding of the class, height and confidence sections of a grid frame (docs/grid-protocol.md). Pure functions over
// caller-owned buffers: no allocation, no exceptions; decoders validate every byte and never read or write out of
// bounds, whatever the input.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace drivable::pipeline::output {

// Upper bounds of each section for a grid of `cells` cells (buffer sizing at start-up).
[[nodiscard]] constexpr std::size_t packed2_bytes(std::size_t cells) noexcept { return (cells + 3) / 4; }
[[nodiscard]] constexpr std::size_t max_height_bytes(std::size_t cells) noexcept { return 3 * cells; }
[[nodiscard]] constexpr std::size_t max_confidence_bytes(std::size_t cells) noexcept { return cells; }

// Class values above 3 are written as 0 (unknown). Returns bytes written.
std::size_t encode_classes_packed2(std::span<const uint8_t> cls, std::span<uint8_t> out) noexcept;
// Run tokens, row-major with rows of `cols` cells. Returns bytes written, or 0 when `out` is too small
// (the caller then falls back to packed2).
std::size_t encode_classes_run(std::span<const uint8_t> cls, int cols, std::span<uint8_t> out) noexcept;

// Writes exactly out.size() cells (= rows * cols). false when `in` is malformed: short, long, an unknown token,
// a run past the grid, or a copy-above run in the first row.
[[nodiscard]] bool decode_classes_packed2(std::span<const uint8_t> in, std::span<uint8_t> out) noexcept;
[[nodiscard]] bool decode_classes_run(std::span<const uint8_t> in, int cols, std::span<uint8_t> out) noexcept;

// Heights of the cells whose class is not unknown, in row-major order: centimetres as int16 (-32768 = no value,
// NaN on decode), each coded as the zigzag LEB128 varint of its difference to the previous coded value.
std::size_t encode_heights(std::span<const uint8_t> cls, std::span<const float> height_m, std::span<uint8_t> out) noexcept;
[[nodiscard]] bool decode_heights(std::span<const uint8_t> in, std::span<const uint8_t> cls, std::span<float> height_m) noexcept;

// Confidence of the cells whose class is not unknown: one byte each, round(p * 255), p clamped to [0, 1].
std::size_t encode_confidence(std::span<const uint8_t> cls, std::span<const float> confidence, std::span<uint8_t> out) noexcept;
[[nodiscard]] bool decode_confidence(std::span<const uint8_t> in, std::span<const uint8_t> cls,
                                     std::span<float> confidence) noexcept;

}  // namespace drivable::pipeline::output
