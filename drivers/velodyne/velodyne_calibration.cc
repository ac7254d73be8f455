// Velodyne calibration files (setup code; may allocate and throw internally, returns a detailed error value).
// Formats: ../shared/specs/lidar-packets.md §6 (ROS YAML: radians, metres; db.xml: degrees, centimetres).
#include <boost/property_tree/ptree.hpp>
#include <boost/property_tree/xml_parser.hpp>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "drivers/velodyne/velodyne.h"

namespace drivable::drivers {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string located(const std::string& path, int line, const std::string& reason) {
  return path + ":" + std::to_string(line) + ": " + reason;
}

// Starts from the model's nominal table so that what no file carries (firing offsets) stays the model's.
Calibration from_model(const SensorModel& model, const std::string& path) {
  Calibration c = model.nominal;
  c.nominal = false;
  c.source = path;
  return c;
}

CalibrationResult load_ros_yaml(const SensorModel& model, const std::string& path) {
  CalibrationResult result;
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::ParserException& e) {
    result.error = located(path, e.mark.line + 1, "YAML syntax: " + e.msg);
    return result;
  } catch (const YAML::Exception& e) {
    result.error = path + ":0: " + e.what();
    return result;
  }
  const YAML::Node lasers = root["lasers"];
  if (!lasers || !lasers.IsSequence()) {
    result.error = located(path, 0, "no 'lasers' list");
    return result;
  }
  if (const YAML::Node n = root["num_lasers"]; n && n.as<int>(-1) != model.lasers) {
    result.error = located(path, n.Mark().line + 1,
                           "num_lasers " + n.as<std::string>("?") + " but " + std::string(model.id) + " has " +
                               std::to_string(model.lasers));
    return result;
  }
  if (static_cast<int>(lasers.size()) != model.lasers) {
    result.error = located(path, lasers.Mark().line + 1,
                           std::to_string(lasers.size()) + " lasers listed but " + std::string(model.id) + " has " +
                               std::to_string(model.lasers));
    return result;
  }
  Calibration c = from_model(model, path);
  std::vector<bool> seen(static_cast<std::size_t>(model.lasers), false);
  for (const YAML::Node& entry : lasers) {
    const int line = entry.Mark().line + 1;
    auto number = [&](const char* key, double fallback, bool required, double& out) -> bool {
      const YAML::Node v = entry[key];
      if (!v) {
        if (required) {
          result.error = located(path, line, std::string("laser entry without '") + key + "'");
          return false;
        }
        out = fallback;
        return true;
      }
      try {
        out = v.as<double>();
      } catch (const YAML::Exception&) {
        result.error = located(path, v.Mark().line + 1, std::string("'") + key + "' is not a number");
        return false;
      }
      if (!std::isfinite(out)) {
        result.error = located(path, v.Mark().line + 1, std::string("'") + key + "' is not finite");
        return false;
      }
      return true;
    };
    double id = 0, rot = 0, vert = 0, dist = 0, dist_x = 0, dist_y = 0, vert_off = 0, horiz_off = 0;
    if (!number("laser_id", 0, true, id) || !number("rot_correction", 0, true, rot) ||
        !number("vert_correction", 0, true, vert) || !number("dist_correction", 0, false, dist) ||
        !number("dist_correction_x", 0, false, dist_x) || !number("dist_correction_y", 0, false, dist_y) ||
        !number("vert_offset_correction", 0, false, vert_off) ||
        !number("horiz_offset_correction", 0, false, horiz_off)) {
      return result;
    }
    const auto laser = static_cast<int>(id);
    if (laser < 0 || laser >= model.lasers || static_cast<double>(laser) != id) {
      result.error = located(path, line, "laser_id " + std::to_string(id) + " out of range");
      return result;
    }
    if (seen[static_cast<std::size_t>(laser)]) {
      result.error = located(path, line, "laser_id " + std::to_string(laser) + " listed twice");
      return result;
    }
    seen[static_cast<std::size_t>(laser)] = true;
    LaserCalibration& l = c.laser[static_cast<std::size_t>(laser)];
    l.elevation_deg = static_cast<float>(vert * kRadToDeg);
    l.azimuth_offset_deg = static_cast<float>(-rot * kRadToDeg);  // rot_correction is subtracted (§2.1)
    l.distance_offset_m = static_cast<float>(dist);
    l.dist_correction_x_m = static_cast<float>(dist_x);
    l.dist_correction_y_m = static_cast<float>(dist_y);
    l.vert_offset_m = static_cast<float>(vert_off);
    l.horiz_offset_m = static_cast<float>(horiz_off);
    // gen_calibration.py sets two_pt_correction_available when both are non-zero (§6); honour the flag if given.
    bool two_point = dist_x != 0.0 && dist_y != 0.0;
    if (const YAML::Node t = entry["two_pt_correction_available"]; t) two_point = t.as<bool>(two_point);
    l.two_point = two_point;
  }
  result.calibration = c;
  return result;
}

CalibrationResult load_db_xml(const SensorModel& model, const std::string& path) {
  namespace pt = boost::property_tree;
  CalibrationResult result;
  pt::ptree tree;
  try {
    std::ifstream in(path);
    if (!in) {
      result.error = located(path, 0, "cannot open");
      return result;
    }
    pt::read_xml(in, tree);
  } catch (const pt::xml_parser_error& e) {
    result.error = located(path, static_cast<int>(e.line()), "XML: " + e.message());
    return result;
  }
  const auto points = tree.get_child_optional("boost_serialization.DB.points_");
  if (!points) {
    result.error = located(path, 0, "no boost_serialization/DB/points_ element (not a db.xml)");
    return result;
  }
  Calibration c = from_model(model, path);
  int index = 0;
  // By position, not by id_ (VeloView's VLS-128.xml repeats ids, §2.6); VeloView files list 64 entries for
  // 16- and 32-laser models, the ones past the model's lasers are ignored.
  for (const auto& [name, item] : *points) {
    if (name != "item") continue;
    if (index >= model.lasers) break;
    const auto px = item.get_child_optional("px");
    if (!px) {
      result.error = located(path, 0, "points_ item " + std::to_string(index) + " has no px");
      return result;
    }
    auto number = [&](const char* key, const char* alt, bool required, double& out) -> bool {
      auto v = px->get_optional<double>(key);
      if (!v && alt != nullptr) v = px->get_optional<double>(alt);
      if (!v) {
        if (!required) {
          out = 0.0;
          return true;
        }
        result.error = located(path, 0, "points_ item " + std::to_string(index) + " has no numeric " + key);
        return false;
      }
      out = *v;
      return std::isfinite(out);
    };
    double rot = 0, vert = 0, dist = 0, dist_x = 0, dist_y = 0, vert_off = 0, horiz_off = 0;
    if (!number("rotCorrection_", nullptr, true, rot) || !number("vertCorrection_", nullptr, true, vert) ||
        !number("distCorrection_", nullptr, false, dist) || !number("distCorrectionX_", nullptr, false, dist_x) ||
        !number("distCorrectionY_", nullptr, false, dist_y) ||
        !number("vertOffsetCorrection_", nullptr, false, vert_off) ||
        !number("horizOffsetCorrection_", "horizOffsetCorection_", false, horiz_off)) {
      if (result.error.empty()) result.error = located(path, 0, "points_ item " + std::to_string(index) + ": bad number");
      return result;
    }
    LaserCalibration& l = c.laser[static_cast<std::size_t>(index)];
    l.elevation_deg = static_cast<float>(vert);
    l.azimuth_offset_deg = static_cast<float>(-rot);
    l.distance_offset_m = static_cast<float>(dist / 100.0);  // centimetres
    l.dist_correction_x_m = static_cast<float>(dist_x / 100.0);
    l.dist_correction_y_m = static_cast<float>(dist_y / 100.0);
    l.vert_offset_m = static_cast<float>(vert_off / 100.0);
    l.horiz_offset_m = static_cast<float>(horiz_off / 100.0);
    l.two_point = dist_x != 0.0 && dist_y != 0.0;
    ++index;
  }
  if (index < model.lasers) {
    result.error = located(path, 0, std::to_string(index) + " lasers listed but " + std::string(model.id) +
                                        " has " + std::to_string(model.lasers));
    return result;
  }
  result.calibration = c;
  return result;
}

}  // namespace

CalibrationResult load_velodyne_calibration(const SensorModel& model, const std::string& path) {
  CalibrationResult result;
  if (path.empty()) {
    result.calibration = model.nominal;
    return result;
  }
  if (!std::filesystem::exists(path)) {
    result.error = located(path, 0, "no such file");
    return result;
  }
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".yaml" || ext == ".yml") return load_ros_yaml(model, path);
  if (ext == ".xml") return load_db_xml(model, path);
  result.error = located(path, 0, "unknown calibration format (expected .yaml/.yml ROS velodyne or .xml db.xml)");
  return result;
}

}  // namespace drivable::drivers
