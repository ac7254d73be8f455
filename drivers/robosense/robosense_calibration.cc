// RoboSense angle.csv (rs_driver: one line per laser, "vert[,horiz]" in degrees, no header) and nebula's
// calibration CSV ("Laser id,Elevation,Azimuth" header, then "id,elev,az" with 1-based ids). Spec §6.
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "drivers/robosense/robosense.h"

namespace drivable::drivers {
namespace {

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const auto first = field.find_first_not_of(" \t\r");
    const auto last = field.find_last_not_of(" \t\r");
    fields.push_back(first == std::string::npos ? std::string() : field.substr(first, last - first + 1));
  }
  return fields;
}

bool parse_float(const std::string& text, float& value) {
  if (text.empty()) return false;
  std::size_t used = 0;
  try {
    value = std::stof(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size();
}

}  // namespace

CalibrationResult load_robosense_calibration(const SensorModel& model, const std::string& path) {
  CalibrationResult result;
  result.calibration = model.nominal;
  if (path.empty()) return result;
  std::ifstream in(path);
  if (!in) {
    result.error = path + ":0: cannot open";
    return result;
  }
  Calibration& c = result.calibration;
  int laser = 0;
  int line_number = 0;
  bool with_ids = false;
  std::string line;
  while (std::getline(in, line)) {
    ++line_number;
    const auto fields = split_fields(line);
    if (fields.empty() || (fields.size() == 1 && fields[0].empty())) continue;
    float first = 0.0f;
    if (line_number == 1 && !parse_float(fields[0], first)) {
      with_ids = true;  // nebula's header line
      continue;
    }
    const std::size_t base = with_ids ? 1 : 0;
    float elevation = 0.0f;
    float azimuth = 0.0f;
    const bool ok = fields.size() > base && fields.size() <= base + 2 && parse_float(fields[base], elevation) &&
                    (fields.size() == base + 1 || parse_float(fields[base + 1], azimuth));
    if (!ok) {
      result.error = path + ":" + std::to_string(line_number) + ": expected \"" + (with_ids ? "id," : "") +
                     "elevation_deg[,azimuth_deg]\"";
      return result;
    }
    if (elevation < -90.0f || elevation > 90.0f || azimuth < -180.0f || azimuth > 180.0f) {
      result.error = path + ":" + std::to_string(line_number) +
                     (elevation < -90.0f || elevation > 90.0f ? ": elevation outside [-90, 90] degrees"
                                                              : ": azimuth offset outside [-180, 180] degrees");
      return result;
    }
    if (laser >= model.lasers) {
      result.error = path + ":" + std::to_string(line_number) + ": more than " + std::to_string(model.lasers) +
                     " lasers for " + std::string(model.id);
      return result;
    }
    c.laser[static_cast<std::size_t>(laser)].elevation_deg = elevation;
    c.laser[static_cast<std::size_t>(laser)].azimuth_offset_deg = azimuth;
    ++laser;
  }
  if (laser != model.lasers) {
    result.error = path + ":" + std::to_string(line_number) + ": " + std::to_string(laser) + " lasers, " +
                   std::string(model.id) + " has " + std::to_string(model.lasers);
    return result;
  }
  c.lasers = model.lasers;
  c.nominal = false;
  c.source = path;
  return result;
}

}  // namespace drivable::drivers
