// The live drop policy as a pure function, so it is testable without threads (docs/runtime.md, "Falling behind").
// The perception thread drains every scan waiting in its input ring at once; of those, only the newest scan of
// each sensor is processed, the older ones are dropped whole and counted. At replay --speed max nothing is dropped.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace drivable::pipeline::runtime {

enum class DropPolicy : uint8_t {
  kDropOldest,  // live and paced replay: never block the ingest side
  kKeepAll,     // replay at --speed max: the ingest side waits for a free frame instead
};

// `sensor_of[i]` is the sensor of the i-th drained scan, oldest first. Sets keep[i]; returns how many are dropped.
std::size_t select_scans(DropPolicy policy, std::span<const uint32_t> sensor_of, std::span<bool> keep) noexcept;

}  // namespace drivable::pipeline::runtime
