// Leishen packet family (C16 / C32 in protocol V3.0 and V4.0, C32W): the factory functions the registry calls.
// Models: c16-v3, c16-v4, c32-v3, c32-v4, c32w — all data tables decoded by one loop.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "drivers/common/decoder.h"
#include "drivers/common/encoder.h"
#include "drivers/common/sensor_model.h"
#include "drivers/registry/registry.h"

namespace drivable::drivers {

// Every Leishen model, in a stable order; pointers stay valid for the program's lifetime.
std::span<const SensorModel* const> leishen_models();

std::unique_ptr<Decoder> make_leishen_decoder(const SensorModel& model, const Calibration& calibration,
                                              const DecoderOptions& options);
// `dual` writes the dual-return layout; aux_packets() emits one device (DIFOP) packet.
std::unique_ptr<PacketEncoder> make_leishen_encoder(const SensorModel& model, const Calibration& calibration,
                                                    bool dual);
// Leishen models have fixed angles; a non-empty path is read as "elevation_deg[,azimuth_offset_deg]" per
// laser (same CSV shape as RoboSense angle.csv). Empty path = nominal table.
CalibrationResult load_leishen_calibration(const SensorModel& model, const std::string& path);

}  // namespace drivable::drivers
