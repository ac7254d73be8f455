// Leishen has no per-unit calibration file (spec §6); for units whose angles differ from the built-in table this
// reads the RoboSense angle.csv shape, one line per laser: "elevation_deg[,azimuth_offset_deg]".
#include <fstream>
#include <sstream>
#include <string>

#include "drivers/leishen/leishen.h"

namespace drivable::drivers {
namespace {

bool parse_line(const std::string& line, float& elevation, float& azimuth) {
  std::istringstream in(line);
  char comma = 0;
  if (!(in >> elevation)) return false;
  azimuth = 0.0f;
  if (in >> comma) {
    if (comma != ',' || !(in >> azimuth)) return false;
  }
  in >> std::ws;
  return in.eof();
}

}  // namespace

CalibrationResult load_leishen_calibration(const SensorModel& model, const std::string& path) {
  CalibrationResult result;
  result.calibration = model.nominal;
  if (path.empty()) return result;
  std::ifstream in(path);
  if (!in) {
    result.error = path + ":0: cannot open";
    return result;
  }
  int laser = 0;
  int line_number = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    float elevation = 0.0f;
    float azimuth = 0.0f;
    if (!parse_line(line, elevation, azimuth)) {
      result.error = path + ":" + std::to_string(line_number) + ": expected \"elevation_deg[,azimuth_offset_deg]\"";
      return result;
    }
    if (laser >= model.lasers || elevation < -90.0f || elevation > 90.0f) {
      result.error = path + ":" + std::to_string(line_number) +
                     (laser >= model.lasers ? ": more lasers than the model has" : ": elevation outside [-90, 90]");
      return result;
    }
    result.calibration.laser[static_cast<std::size_t>(laser)].elevation_deg = elevation;
    result.calibration.laser[static_cast<std::size_t>(laser)].azimuth_offset_deg = azimuth;
    ++laser;
  }
  if (laser != model.lasers) {
    result.error = path + ":" + std::to_string(line_number) + ": " + std::to_string(laser) + " lasers, " +
                   std::string(model.id) + " has " + std::to_string(model.lasers);
    return result;
  }
  result.calibration.nominal = false;
  result.calibration.source = path;
  return result;
}

}  // namespace drivable::drivers
