// A packet family's decoder: one loop over the bytes of a data packet, driven by its SensorModel table,
// writing returns into a ScanAssembler. Validation results are values, counted by kind; never an exception.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

class ScanAssembler;

enum class PacketError : uint8_t {
  kNone = 0,
  kTruncated,      // shorter than the model's packet size
  kBadMagic,       // header magic bytes wrong (RoboSense, Leishen DIFOP)
  kBadBlockFlag,   // block flag not one the model sends
  kBadAzimuth,     // azimuth past 360.00 degrees (36000 itself means 0, see the spec's real-capture notes)
  kWrongModel,     // the packet is of another model (size, layout or model byte disagree)
  kDuplicate,      // same azimuth and time as the previous packet
  kOutOfOrder,     // azimuth ran backwards without a wrap
  kCount
};

const char* to_string(PacketError e) noexcept;

struct DecodeCounters {
  uint64_t data_packets = 0;      // accepted data packets
  uint64_t aux_packets = 0;       // accepted position / DIFOP packets
  uint64_t points = 0;            // returns written to the assembler
  uint64_t out_of_range = 0;      // returns past max_range_m or before min_range_m, dropped
  std::array<uint64_t, static_cast<std::size_t>(PacketError::kCount)> rejected{};  // by PacketError
  uint64_t time_jumps = 0;        // sensor time went backwards or leapt ahead by more than a second
  uint64_t time_stalls = 0;       // sensor time did not advance between packets
  uint64_t model_byte_mismatch = 0;  // the model byte says another model (warning only, see MANIFEST caveats)
};

struct DecoderOptions {
  bool dual_layers = false;     // keep both returns (layer 1 = the other one) in dual-return mode
  bool prefer_last = false;     // layer 0 = last return instead of strongest (dual mode)
  bool sensor_time = false;     // point time from the sensor's clock instead of the host receive time
  float min_range_m = 0.3f;
};

class Decoder {
 public:
  virtual ~Decoder() = default;
  // One UDP payload of the data port. host_time_ns: receive time (CLOCK_REALTIME ns), or capture time in replay.
  [[nodiscard]] virtual PacketError decode(std::span<const uint8_t> payload, int64_t host_time_ns,
                                           ScanAssembler& out) noexcept = 0;
  // One UDP payload of the aux port (position packet, DIFOP). May update the calibration (RoboSense DIFOP).
  [[nodiscard]] virtual PacketError decode_aux(std::span<const uint8_t> payload, int64_t host_time_ns) noexcept = 0;
  [[nodiscard]] virtual const SensorModel& model() const noexcept = 0;
  [[nodiscard]] virtual const Calibration& calibration() const noexcept = 0;
  [[nodiscard]] virtual const DecodeCounters& counters() const noexcept = 0;
  [[nodiscard]] virtual ReturnMode return_mode() const noexcept = 0;  // as last seen in a packet
};

}  // namespace drivable::drivers
