// A sensor model as data: what the decoder loop of its packet family needs to know, and its nominal angle table.
// One SensorModel per model identifier (see drivers/registry/registry.h); no code per model.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace drivable::drivers {

enum class Family : uint8_t { kVelodyne, kRoboSense, kLeishen };
enum class ReturnMode : uint8_t { kStrongest, kLast, kDual, kUnknown };

inline constexpr int kMaxLasers = 128;

// Geometry and timing of one laser. Index = laser id = the record's position inside its firing group,
// as the sensor sends it (not the image row).
struct LaserCalibration {
  float elevation_deg = 0.0f;       // vertical angle, positive up
  float azimuth_offset_deg = 0.0f;  // added to the group azimuth (Velodyne: minus rot_correction; RoboSense horizontal cali)
  float firing_offset_us = 0.0f;    // firing time of this laser after the start of its group
  float distance_offset_m = 0.0f;   // added to the raw distance (Velodyne dist_correction)
  float vert_offset_m = 0.0f;       // Velodyne vert_offset_correction
  float horiz_offset_m = 0.0f;      // Velodyne horiz_offset_correction
  // Velodyne HDL-64E two-point distance correction (ROS YAML dist_correction_x/_y, db.xml distCorrectionX_/Y_),
  // metres; used only when two_point is set (both values non-zero in the file).
  float dist_correction_x_m = 0.0f;
  float dist_correction_y_m = 0.0f;
  bool two_point = false;
};

struct Calibration {
  int lasers = 0;
  std::array<LaserCalibration, kMaxLasers> laser{};
  float optical_centre_offset_m = 0.0f;  // RoboSense lens-centre offset (rs-helios: 0.03498 m); 0 elsewhere
  bool nominal = true;                   // built-in table (not from a unit file or the sensor's DIFOP)
  std::string source = "built-in";       // file path or "difop"
};

struct SensorModel {
  std::string_view id;           // model identifier used in configuration and on command lines, e.g. "vlp16"
  std::string_view description;  // e.g. "Velodyne VLP-16"
  Family family = Family::kVelodyne;
  int variant = 0;               // family-specific layout selector (the family's own enum, stored as int)
  int lasers = 0;
  uint16_t data_port = 0;        // vendor default UDP port of data packets
  uint16_t aux_port = 0;         // position (Velodyne) or DIFOP (RoboSense, Leishen) port; 0 = none
  uint16_t packet_bytes = 0;     // data payload size in bytes
  int groups_per_packet = 0;     // firing groups (azimuth columns of the raw stream) in one data packet
  double group_period_us = 0.0;  // time between two firing groups
  double distance_unit_m = 0.0;  // range LSB
  double max_range_m = 0.0;      // returns beyond this are counted as out of range and dropped
  Calibration nominal;           // built-in table; per-unit calibration replaces it when given

  // Azimuth columns of one rotation at `rpm`: one column per firing group, round(60e6 / (rpm * group_period_us)),
  // at least 1. rpm outside 300..1200 is clamped to that range.
  [[nodiscard]] int columns_at(double rpm) const noexcept;
};

// Result of loading a calibration file (setup code). Declared here so that family libraries can return it
// without depending on the registry; drivers/registry/registry.h re-exports it.
struct CalibrationResult {
  Calibration calibration;
  std::string error;  // empty on success; otherwise "file:line: reason"
  [[nodiscard]] bool ok() const noexcept { return error.empty(); }
};

}  // namespace drivable::drivers
