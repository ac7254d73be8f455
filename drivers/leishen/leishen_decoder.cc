// The Decoder interface over the Leishen family loop, writing into the real ScanAssembler.
#include <memory>

#include "drivers/common/scan_assembler.h"
#include "drivers/leishen/leishen.h"
#include "drivers/leishen/leishen_core.h"

namespace drivable::drivers {
namespace {

class LeishenDecoder final : public Decoder {
 public:
  LeishenDecoder(const SensorModel& model, const Calibration& calibration, const DecoderOptions& options)
      : core_(model, calibration, options) {}

  PacketError decode(std::span<const uint8_t> payload, int64_t host_time_ns, ScanAssembler& out) noexcept override {
    return core_.decode(payload, host_time_ns, out);
  }
  PacketError decode_aux(std::span<const uint8_t> payload, int64_t host_time_ns) noexcept override {
    return core_.decode_difop(payload, host_time_ns);
  }
  const SensorModel& model() const noexcept override { return core_.model(); }
  const Calibration& calibration() const noexcept override { return core_.calibration(); }
  const DecodeCounters& counters() const noexcept override { return core_.counters(); }
  ReturnMode return_mode() const noexcept override { return core_.return_mode(); }

 private:
  LeishenCore core_;
};

}  // namespace

std::unique_ptr<Decoder> make_leishen_decoder(const SensorModel& model, const Calibration& calibration,
                                              const DecoderOptions& options) {
  return std::make_unique<LeishenDecoder>(model, calibration, options);
}

}  // namespace drivable::drivers
