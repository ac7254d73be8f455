// RoboSense packet family (MSOP data + DIFOP device info): the factory functions the registry calls.
// Models: rs16, rs32, rs-helios, rs-helios-16p, rs-ruby, rs-bpearl — all data tables decoded by one loop.
#pragma once

#include <memory>
#include <span>
#include <string>

#include "drivers/common/decoder.h"
#include "drivers/common/encoder.h"
#include "drivers/common/sensor_model.h"
#include "drivers/registry/registry.h"

namespace drivable::drivers {

// Every RoboSense model, in a stable order; pointers stay valid for the program's lifetime.
std::span<const SensorModel* const> robosense_models();

// `calibration` is the starting angle table (usually model.nominal); a DIFOP packet given to decode_aux()
// replaces it with the sensor's own table (Calibration::nominal becomes false, source "difop").
std::unique_ptr<Decoder> make_robosense_decoder(const SensorModel& model, const Calibration& calibration,
                                                const DecoderOptions& options);
// `dual` writes the dual-return MSOP layout; aux_packets() emits one DIFOP carrying `calibration`'s angles.
std::unique_ptr<PacketEncoder> make_robosense_encoder(const SensorModel& model, const Calibration& calibration,
                                                      bool dual);
// RoboSense angle.csv: one line per laser, "elevation_deg,azimuth_offset_deg". Empty path = nominal table.
CalibrationResult load_robosense_calibration(const SensorModel& model, const std::string& path);

}  // namespace drivable::drivers
