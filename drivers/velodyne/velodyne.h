// Velodyne packet family (legacy 1206-byte data packets): the factory functions the registry calls.
// Models: vlp16, vlp16-hires, vlp32c, hdl32e, hdl64e-s2, hdl64e-s3, vls128 — data tables (velodyne_models.h)
// decoded by one loop (velodyne_decoder.cc).
#pragma once

#include <memory>
#include <span>
#include <string>

#include "drivers/common/decoder.h"
#include "drivers/common/encoder.h"
#include "drivers/common/sensor_model.h"

namespace drivable::drivers {

// Every Velodyne model, in a stable order; pointers stay valid for the program's lifetime.
std::span<const SensorModel* const> velodyne_models();

std::unique_ptr<Decoder> make_velodyne_decoder(const SensorModel& model, const Calibration& calibration,
                                               const DecoderOptions& options);
// `dual` writes the dual-return layout (VLP-16/32C/HDL-32E block pairs, HDL-64E S3 block quads, VLS-128 one
// sequence of 8 blocks). GroupReturns::range_m is the strongest return, second_range_m the last one.
std::unique_ptr<PacketEncoder> make_velodyne_encoder(const SensorModel& model, const Calibration& calibration,
                                                     bool dual);
// ROS velodyne YAML (*.yaml, *.yml; radians and metres) or VeloView db.xml (*.xml; degrees and centimetres).
// The file's laser count must equal the model's. Firing offsets stay the model's (no file carries them).
// Empty path = the model's nominal table.
CalibrationResult load_velodyne_calibration(const SensorModel& model, const std::string& path);

}  // namespace drivable::drivers
