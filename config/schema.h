// The configuration schema, private to config/: every YAML key, its type and its allowed values, said once.
// describe(visitor, value) walks one struct field by field; the reader (loader.cc), the checker (validate.cc),
// the writer (writer.cc) and the reload classifier (reload.cc) are visitors, so a key name or a range is never
// repeated. Ranges that involve two fields (vehicle cell inside the grid, posterior_min < posterior_max, ...)
// are in cross_check().
#pragma once

#include <array>
#include <concepts>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "config/config.h"
#include "config/loader.h"

namespace drivable::config::schema {

inline constexpr double kUnbounded = std::numeric_limits<double>::max();

struct IntRule {
  long long min;
  long long max;
};

struct RealRule {
  double min;
  double max;
  bool min_open;  // true: the value must be > min, not >= min
  bool max_open;  // true: the value must be < max
};

struct TextRule {
  bool required;                              // absent or empty is "missing required key"; otherwise the
                                              // key may be left out (default kept) but must pass `allowed`
  const std::vector<std::string>* allowed;    // nullptr = any text
  std::string_view what;                      // names the list in "unknown <what> 'x'"
};

// A list of maps; `required` means it must be present and hold at least one entry.
struct ListRule {
  bool required;
};

enum class AddressRule : uint8_t {
  kAny,                // IPv4 address, 0.0.0.0 allowed (bind addresses)
  kOptional,           // empty or kAny
  kOptionalMulticast,  // empty or 224.0.0.0/4
  kDestination,        // IPv4 address other than 0.0.0.0 (unicast or multicast)
  kSource,             // unicast sender: not 0.0.0.0, not multicast
};

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

inline constexpr std::array<EnumName<ReturnChoice>, 3> kReturnNames{
    {{ReturnChoice::kStrongest, "strongest"}, {ReturnChoice::kLast, "last"}, {ReturnChoice::kFirst, "first"}}};
inline constexpr std::array<EnumName<TimePolicy>, 2> kTimeNames{
    {{TimePolicy::kHost, "host"}, {TimePolicy::kSensor, "sensor"}}};
inline constexpr std::array<EnumName<FusionMethod>, 3> kFusionNames{
    {{FusionMethod::kBayes, "bayes"}, {FusionMethod::kVote2, "vote2"}, {FusionMethod::kVote3, "vote3"}}};
inline constexpr std::array<EnumName<LogTarget>, 3> kLogTargetNames{
    {{LogTarget::kAuto, "auto"}, {LogTarget::kConsole, "console"}, {LogTarget::kJournal, "journal"}}};

template <class E, std::size_t N>
std::string_view name_of(E value, const std::array<EnumName<E>, N>& names) {
  for (const auto& n : names) {
    if (n.value == value) return n.name;
  }
  return "?";
}

const std::vector<std::string>& log_levels();    // trace, debug, info, warn, error, off
const std::vector<std::string>& thread_names();  // ingest, perception, output

// Each returns the reason the value breaks the rule, or nullopt when it is allowed.
std::optional<std::string> check(long long value, const IntRule& rule);
std::optional<std::string> check(double value, const RealRule& rule);
std::optional<std::string> check(const std::string& value, const TextRule& rule);
std::optional<std::string> check(const std::string& value, AddressRule rule);

// Scalars as the writer prints them: shortest text that reads back to the same double; double-quoted strings.
std::string format_real(double value);
std::string quote(std::string_view text);

// Rules between fields, on a configuration whose defaults are applied; errors carry key paths but no line.
std::vector<ConfigError> cross_check(const Config& config);

// ---- Ranges (docs/configuration.md gives the reasons) ----
inline constexpr IntRule kPortOrZero{0, 65535};  // 0 = the model's default port (sensors) or none (pose input)
inline constexpr IntRule kPort{1, 65535};
inline constexpr IntRule kGridCells{1, 10000};
inline constexpr IntRule kGridIndex{0, 9999};
inline constexpr IntRule kOffsetCells{1, 100};
inline constexpr IntRule kCount{1, 1000};
inline constexpr IntRule kPixels{1, 10'000'000};
inline constexpr IntRule kReceiveBuffer{4096, 1LL << 30};
inline constexpr IntRule kFrames{3, 64};
inline constexpr IntRule kScanWindow{1, 64};
inline constexpr IntRule kCore{-1, 1023};
inline constexpr IntRule kPriority{0, 99};
inline constexpr IntRule kTtl{0, 255};
inline constexpr IntRule kDatagram{256, 1472};

inline constexpr RealRule kPositive{0.0, kUnbounded, true, false};
inline constexpr RealRule kNonNegative{0.0, kUnbounded, false, false};
inline constexpr RealRule kOffsetMetres{-100.0, 100.0, false, false};
inline constexpr RealRule kTiltDegrees{-180.0, 180.0, false, false};
inline constexpr RealRule kYawDegrees{-360.0, 360.0, false, false};
inline constexpr RealRule kRpm{300.0, 1200.0, false, false};
inline constexpr RealRule kAzimuth{0.0, 360.0, false, true};
inline constexpr RealRule kMinRange{0.0, 50.0, false, false};
inline constexpr RealRule kCellMetres{0.0, 5.0, true, false};
inline constexpr RealRule kOpenUnit{0.0, 1.0, true, true};
inline constexpr RealRule kStatusPeriod{0.0, 3600.0, true, false};

inline constexpr TextRule kFreeText{false, nullptr, "value"};

template <class T, class U>
concept Is = std::same_as<std::remove_const_t<T>, U>;

// ---- The schema: YAML key names in file order. Visitors see const or non-const structs alike. ----

template <class V, Is<Pose> P>
void describe(V& v, P& p) {
  v.real("x", p.x_m, kOffsetMetres);
  v.real("y", p.y_m, kOffsetMetres);
  v.real("z", p.z_m, kOffsetMetres);
  v.real("roll", p.roll_deg, kTiltDegrees);
  v.real("pitch", p.pitch_deg, kTiltDegrees);
  v.real("yaw", p.yaw_deg, kYawDegrees);
}

template <class V, Is<SensorConfig> S>
void describe(V& v, S& s) {
  v.text("id", s.id, kFreeText);
  v.text("model", s.model, TextRule{true, &known_models(), "model"});
  v.address("bind_address", s.bind_address, AddressRule::kAny);
  v.integer("port", s.port, kPortOrZero);
  v.integer("aux_port", s.aux_port, kPortOrZero);
  v.address("multicast_group", s.multicast_group, AddressRule::kOptionalMulticast);
  v.addresses("allowed_sources", s.allowed_sources, AddressRule::kSource);
  v.integer("receive_buffer_bytes", s.receive_buffer_bytes, kReceiveBuffer);
  v.text("calibration", s.calibration, kFreeText);
  v.optional_section("mount", s.mount);
  v.choice("return", s.return_choice, kReturnNames);
  v.choice("time", s.time_policy, kTimeNames);
  v.real("rpm", s.rpm, kRpm);
  v.optional_real("cut_angle", s.cut_angle_deg, kAzimuth);
  v.real("min_range_m", s.min_range_m, kMinRange);
}

template <class V, Is<GridConfig> G>
void describe(V& v, G& g) {
  v.integer("rows", g.rows, kGridCells);
  v.integer("cols", g.cols, kGridCells);
  v.real("cell_m", g.cell_m, kCellMetres);
  v.integer("vehicle_row", g.vehicle_row, kGridIndex);
  v.integer("vehicle_col", g.vehicle_col, kGridIndex);
}

template <class V, Is<PerceptionConfig> P>
void describe(V& v, P& p) {
  v.real("obstacle_spread_m", p.obstacle_spread_m, kPositive);
  v.real("overhead_clearance_m", p.overhead_clearance_m, kPositive);
  v.real("ground_height_limit_m", p.ground_height_limit_m, kPositive);
  v.real("low_point_band_m", p.low_point_band_m, kPositive);
  v.real("point_ground_m", p.point_ground_m, kPositive);
  v.integer("extremum_offset_near", p.extremum_offset_near, kOffsetCells);
  v.integer("extremum_offset_far", p.extremum_offset_far, kOffsetCells);
  v.real("angle_smoothness", p.angle_smoothness, kPositive);
  v.real("distance_smoothness_factor", p.distance_smoothness_factor, kPositive);
  v.integer("smoothness_neighbours", p.smoothness_neighbours, kCount);
  v.integer("min_road_component", p.min_road_component, kPixels);
  v.real("blind_radius_margin_m", p.blind_radius_margin_m, kNonNegative);
  v.real("obstacle_closing_m", p.obstacle_closing_m, kPositive);
  v.choice("fusion", p.fusion, kFusionNames);
  v.real("fusion_lambda", p.fusion_lambda, kPositive);
  v.real("posterior_min", p.posterior_min, kOpenUnit);
  v.real("posterior_max", p.posterior_max, kOpenUnit);
  v.integer("posterior_window", p.posterior_window, kScanWindow);
  v.flag("estimate_mount", p.estimate_mount);
  v.real("vegetation_range_noise_m", p.vegetation_range_noise_m, kNonNegative);
  v.real("vegetation_max_height_m", p.vegetation_max_height_m, kPositive);
}

template <class V, Is<StageThread> T>
void describe(V& v, T& t) {
  v.text("name", t.name, TextRule{true, &thread_names(), "thread"});
  v.integer("core", t.core, kCore);
  v.integer("priority", t.priority, kPriority);
}

template <class V, Is<RuntimeConfig> R>
void describe(V& v, R& r) {
  v.integer("frames", r.frames, kFrames);
  v.list("threads", r.threads, ListRule{false});
  v.flag("lock_memory", r.lock_memory);
}

template <class V, Is<OutputConfig> O>
void describe(V& v, O& o) {
  v.address("destination", o.destination, AddressRule::kDestination);
  v.integer("port", o.port, kPort);
  v.integer("multicast_ttl", o.multicast_ttl, kTtl);
  v.address("multicast_interface", o.multicast_interface, AddressRule::kOptional);
  v.flag("height_layer", o.height_layer);
  v.flag("confidence_layer", o.confidence_layer);
  v.integer("max_datagram_bytes", o.max_datagram_bytes, kDatagram);
}

template <class V, Is<PoseInputConfig> P>
void describe(V& v, P& p) {
  v.address("bind_address", p.bind_address, AddressRule::kAny);
  v.integer("port", p.port, kPortOrZero);
}

template <class V, Is<LoggingConfig> L>
void describe(V& v, L& l) {
  v.text("level", l.level, TextRule{false, &log_levels(), "log level"});
  v.choice("target", l.target, kLogTargetNames);
  v.real("status_interval_s", l.status_interval_s, kStatusPeriod);
}

template <class V, Is<Config> C>
void describe(V& v, C& c) {
  v.list("sensors", c.sensors, ListRule{true});
  v.section("grid", c.grid);
  v.section("perception", c.perception);
  v.section("runtime", c.runtime);
  v.section("output", c.output);
  v.section("pose_input", c.pose_input);
  v.section("logging", c.logging);
}

// Key path of a child: "grid" + "rows" = "grid.rows"; "" + "grid" = "grid".
inline std::string child_path(const std::string& parent, std::string_view key) {
  std::string path = parent;
  if (!path.empty()) path += '.';
  path += key;
  return path;
}

inline std::string item_path(const std::string& list, std::size_t index) {
  return list + "[" + std::to_string(index) + "]";
}

}  // namespace drivable::config::schema
