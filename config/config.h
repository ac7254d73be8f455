// The daemon's configuration as plain values: one struct per unit, every field with its unit and default.
// Built and validated once by load_config() (config/loader.h); nothing on the hot path reads YAML.
// The documented default file is config/drivabled.yaml; keep the two in step (test/config checks it).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace drivable::config {

// Mounting pose of a sensor in the vehicle frame (x forward, y left, z up; origin on the ground below
// the rear axle unless the user chooses otherwise). Metres and degrees; rotation applied roll, pitch, yaw (Z-Y-X).
struct Pose {
  double x_m = 0.0, y_m = 0.0, z_m = 0.0;
  double roll_deg = 0.0, pitch_deg = 0.0, yaw_deg = 0.0;

  friend bool operator==(const Pose&, const Pose&) = default;
};

enum class ReturnChoice : uint8_t { kStrongest, kLast, kFirst };  // the return the pipeline uses (layer 0)
enum class TimePolicy : uint8_t { kHost, kSensor };               // packet time: host receive time or sensor clock

struct SensorConfig {
  std::string id;                            // free name used in logs and status; default "sensor<N>"
  std::string model;                         // model identifier, e.g. "vlp16" (required)
  std::string bind_address = "0.0.0.0";      // IPv4 address to bind the data socket to
  uint16_t port = 0;                         // UDP data port; 0 = the model's default (2368, 6699, ...)
  uint16_t aux_port = 0;                     // position/DIFOP port; 0 = the model's default; 65535 = off
  std::string multicast_group;               // empty = no multicast join
  std::vector<std::string> allowed_sources;  // sender IPv4 addresses; empty = accept any
  int receive_buffer_bytes = 8 * 1024 * 1024;  // SO_RCVBUF request, bytes
  std::string calibration;                   // calibration file path; empty = built-in table / DIFOP
  std::optional<Pose> mount;                 // absent = estimated from the ground by the pipeline
  ReturnChoice return_choice = ReturnChoice::kStrongest;
  TimePolicy time_policy = TimePolicy::kHost;
  double rpm = 600.0;                        // nominal spin rate, 300..1200; sizes the range image columns
  std::optional<double> cut_angle_deg;       // rotation boundary azimuth, [0, 360); absent = azimuth wrap
  double min_range_m = 0.3;                  // returns closer than this are dropped (self hits)

  friend bool operator==(const SensorConfig&, const SensorConfig&) = default;
};

// Elevation-map geometry (double-projection paper, Eq. 2): rows along x (forward), columns along y.
struct GridConfig {
  int rows = 750;            // cells along x (forward)
  int cols = 500;            // cells along y (left)
  double cell_m = 0.2;       // cell edge, metres
  int vehicle_row = 250;     // cell of the vehicle origin along x
  int vehicle_col = 250;     // cell of the vehicle origin along y

  friend bool operator==(const GridConfig&, const GridConfig&) = default;
};

enum class FusionMethod : uint8_t { kBayes, kVote2, kVote3 };

// Thresholds of the double-projection method; paper values as defaults. All of these change live on SIGHUP.
struct PerceptionConfig {
  double obstacle_spread_m = 0.15;     // Max-Min elevation: vertical spread above which a cell is an obstacle
  double overhead_clearance_m = 2.5;   // points this far above the cell's lowest point / the ground model are overhead
  double ground_height_limit_m = 5.0;  // H, Eq. 5 normalisation factor / ground search limit
  double low_point_band_m = 0.05;      // vh_th, Eq. 5: points within this of the cell minimum form L
  double point_ground_m = 0.15;        // Eq. 4: |M_g - z| below this is ground
  int extremum_offset_near = 3;        // Eq. 7 cross-neighbourhood offsets, cells
  int extremum_offset_far = 7;
  double angle_smoothness = 0.75;      // S_ath, Eq. 9
  double distance_smoothness_factor = 1.75;  // S_dth as a multiple of the flat-ground spacing, 1.5..2
  int smoothness_neighbours = 10;      // ground points on each side in the same beam, Eq. 9
  int min_road_component = 200;        // range-map pixels; smaller components are not road
  double blind_radius_margin_m = 0.5;  // added to the computed blind circle radius
  double obstacle_closing_m = 1.6;     // d_th, reachable-area obstacle closing
  FusionMethod fusion = FusionMethod::kBayes;
  double fusion_lambda = 1.2;          // Eq. 24-25 decision threshold
  double posterior_min = 0.1, posterior_max = 0.9;  // Eq. 26-29 clamp
  int posterior_window = 4;            // Eq. 30 smoothing, scans
  bool estimate_mount = true;          // estimate height/roll/pitch from the ground and warn on disagreement
  double vegetation_range_noise_m = 0.01;  // E20: the sensor's range noise (1 sigma); jumps under 3x its height effect are noise
  double vegetation_max_height_m = 0.2;    // E20: grass whose patch is at most this high is driven over

  friend bool operator==(const PerceptionConfig&, const PerceptionConfig&) = default;
};

struct StageThread {
  std::string name;   // "ingest", "perception", "perception-lane", "output"
  int core = -1;      // CPU to pin to; -1 = not pinned
  int priority = 0;   // SCHED_FIFO priority 1..99; 0 = normal scheduling

  friend bool operator==(const StageThread&, const StageThread&) = default;
};

struct RuntimeConfig {
  int frames = 6;                    // preallocated scan frames in the pool, >= 3
  // default: ingest core 0 prio 50, perception core 1 prio 40, perception-lane core 0 prio 40, output core 1 prio 30
  std::vector<StageThread> threads;
  bool lock_memory = true;           // mlockall at start-up (warns once when not permitted)

  friend bool operator==(const RuntimeConfig&, const RuntimeConfig&) = default;
};

struct OutputConfig {
  std::string destination = "127.0.0.1";  // IPv4 unicast or multicast address
  uint16_t port = 7400;
  int multicast_ttl = 1;
  std::string multicast_interface;        // IPv4 address of the interface; empty = kernel's choice
  bool height_layer = false;              // add the ground-height layer to each frame
  bool confidence_layer = false;          // add the drivable-posterior layer to each frame
  int max_datagram_bytes = 1472;          // UDP payload per datagram, 256..1472

  friend bool operator==(const OutputConfig&, const OutputConfig&) = default;
};

struct PoseInputConfig {
  std::string bind_address = "0.0.0.0";
  uint16_t port = 0;      // UDP pose messages (docs/pose-protocol.md); 0 = none (vehicle assumed still)

  friend bool operator==(const PoseInputConfig&, const PoseInputConfig&) = default;
};

enum class LogTarget : uint8_t { kAuto, kConsole, kJournal };

struct LoggingConfig {
  std::string level = "info";        // trace, debug, info, warn, error, off
  LogTarget target = LogTarget::kAuto;  // auto = journal under systemd (JOURNAL_STREAM set), console otherwise
  double status_interval_s = 5.0;    // period of the counters line and of the systemd STATUS= update

  friend bool operator==(const LoggingConfig&, const LoggingConfig&) = default;
};

struct Config {
  std::string source_file;  // path the configuration was read from ("<defaults>" when built in code)
  std::vector<SensorConfig> sensors;
  GridConfig grid;
  PerceptionConfig perception;
  RuntimeConfig runtime;
  OutputConfig output;
  PoseInputConfig pose_input;
  LoggingConfig logging;

  friend bool operator==(const Config&, const Config&) = default;
};

}  // namespace drivable::config
