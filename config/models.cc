// Model identifiers the configuration accepts, and the one-sensor default configuration.
#include <string>
#include <vector>

#include "config/loader.h"

namespace drivable::config {

const std::vector<std::string>& known_models() {
  // Same identifiers as the driver registry (drivers/registry); Velodyne, RoboSense, Leishen in that order.
  static const std::vector<std::string> kModels{
      "vlp16", "vlp16-hires", "vlp32c", "hdl32e", "hdl64e-s2", "hdl64e-s3", "vls128",                 // Velodyne
      "rs16",  "rs32",        "rs-helios", "rs-helios-16p", "rs-ruby", "rs-bpearl",                   // RoboSense
      "c16-v3", "c16-v4",     "c32-v3", "c32-v4", "c32w",                                             // Leishen
  };
  return kModels;
}

Config default_config_for_sensor(const std::string& model, const std::string& calibration) {
  Config config;
  config.source_file = "<defaults>";
  SensorConfig sensor;
  sensor.model = model;
  sensor.calibration = calibration;
  config.sensors.push_back(sensor);
  apply_defaults(config);
  return config;
}

}  // namespace drivable::config
