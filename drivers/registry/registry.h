// Model identifier -> model table, decoder, encoder and calibration loader, over every packet family.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "drivers/common/decoder.h"
#include "drivers/common/encoder.h"
#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

// Every supported model, in a stable order.
std::span<const SensorModel* const> all_models();
// nullptr when the identifier is unknown.
const SensorModel* find_model(std::string_view id);

// CalibrationResult is declared in drivers/common/sensor_model.h.
// Loads a calibration file in the formats the model's family accepts (Velodyne ROS YAML and db.xml,
// RoboSense angle.csv, ...). An empty path returns the model's nominal table.
CalibrationResult load_calibration(const SensorModel& model, const std::string& path);

std::unique_ptr<Decoder> make_decoder(const SensorModel& model, const Calibration& calibration,
                                      const DecoderOptions& options);
// `dual` selects the dual-return encoding where the model has one.
std::unique_ptr<PacketEncoder> make_encoder(const SensorModel& model, const Calibration& calibration, bool dual);

}  // namespace drivable::drivers
