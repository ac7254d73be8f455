// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), the checksum of every grid frame (docs/grid-protocol.md).
// Table-driven, no allocation; the same function on the sender and in the receiver library.
#pragma once

#include <cstdint>
#include <span>

namespace drivable::pipeline::output {

// Continues a running CRC: crc32c(b, crc32c(a)) == crc32c(a ++ b). Start with 0.
[[nodiscard]] uint32_t crc32c(std::span<const uint8_t> bytes, uint32_t crc = 0) noexcept;

}  // namespace drivable::pipeline::output
