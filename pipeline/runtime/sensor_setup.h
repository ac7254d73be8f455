// Builds the runtime's SensorSetup list from the configuration through the drivers registry (model table,
// calibration file, decoder, image geometry, mounting pose). Setup code: throws std::runtime_error naming the
// sensor and the problem (unknown model, unreadable calibration).
#pragma once

#include <vector>

#include "config/config.h"
#include "pipeline/runtime/runtime.h"

namespace drivable::pipeline::runtime {

std::vector<SensorSetup> make_sensor_setups(const config::Config& config);

}  // namespace drivable::pipeline::runtime
