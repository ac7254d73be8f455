// The Decoder interface over the RoboSense family loop, writing into the real ScanAssembler.
#include <memory>

#include "drivers/common/scan_assembler.h"
#include "drivers/robosense/robosense.h"
#include "drivers/robosense/robosense_core.h"

namespace drivable::drivers {
namespace {

class RoboSenseDecoder final : public Decoder {
 public:
  RoboSenseDecoder(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options)
      : core_(model, calibration, options) {}

  PacketError decode(std::span<const uint8_t> payload, int64_t host_time_ns, ScanAssembler& out) noexcept override {
    return core_.decode(payload, host_time_ns, out);
  }
  PacketError decode_aux(std::span<const uint8_t> payload, int64_t /*host_time_ns*/) noexcept override {
    return core_.decode_difop(payload);
  }
  const SensorModel& model() const noexcept override { return core_.model(); }
  const Calibration& calibration() const noexcept override { return core_.calibration(); }
  const DecodeCounters& counters() const noexcept override { return core_.counters(); }
  ReturnMode return_mode() const noexcept override { return core_.return_mode(); }

 private:
  RoboSenseCore core_;
};

}  // namespace

std::unique_ptr<Decoder> make_robosense_decoder(const SensorModel& model, const Calibration& calibration,
                                                const DecoderOptions& options) {
  return std::make_unique<RoboSenseDecoder>(model, calibration, options);
}

}  // namespace drivable::drivers
