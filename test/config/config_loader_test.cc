// The loader's error reporting: every kind of error, located by file, 1-based line and column, and key path,
// all of them in one run. Positions are counted by hand from the YAML text in each test.
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "config/loader.h"

namespace drivable::config {
namespace {

constexpr std::string_view kFile = "test.yaml";
// A valid file of three lines that the tests below extend; its sensor map starts at line 2, column 5.
constexpr std::string_view kOneSensor = "sensors:\n  - model: vlp16\n    port: 2368\n";

std::string all(const LoadResult& r) {
  std::string out;
  for (const auto& e : r.errors) out += "\n  " + e.to_string();
  return out;
}

// Exactly one error, at `path`, `line`, `column`, whose reason contains `reason`.
::testing::AssertionResult single_error(const LoadResult& r, std::string_view path, int line, int column,
                                        std::string_view reason) {
  if (r.errors.size() != 1) return ::testing::AssertionFailure() << r.errors.size() << " errors:" << all(r);
  const ConfigError& e = r.errors.front();
  if (e.file != kFile || e.key_path != path || e.line != line || e.column != column ||
      e.reason.find(reason) == std::string::npos) {
    return ::testing::AssertionFailure() << "got " << e.to_string() << ", expected " << path << " at " << line << ":"
                                         << column << " with '" << reason << "'";
  }
  return ::testing::AssertionSuccess();
}

LoadResult parse(std::string_view text) { return parse_config(text, std::string(kFile)); }
LoadResult parse_extended(std::string_view extra) { return parse(std::string(kOneSensor) + std::string(extra)); }

TEST(ConfigLoader, MinimalFileLoads) {
  const LoadResult r = parse(kOneSensor);
  ASSERT_TRUE(r.ok()) << all(r);
  ASSERT_EQ(r.config.sensors.size(), 1u);
  EXPECT_EQ(r.config.sensors[0].model, "vlp16");
  EXPECT_EQ(r.config.sensors[0].port, 2368);
  EXPECT_EQ(r.config.source_file, kFile);
}

TEST(ConfigLoader, UnknownKeyInSensorNamesPathAndLine) {
  const LoadResult r = parse("sensors:\n  - model: vlp16\n    colour: red\n");
  EXPECT_TRUE(single_error(r, "sensors[0].colour", 3, 5, "unknown key"));
}

TEST(ConfigLoader, UnknownKeysAtEveryLevel) {
  EXPECT_TRUE(single_error(parse_extended("gird:\n  rows: 5\n"), "gird", 4, 1, "unknown key"));
  EXPECT_TRUE(single_error(parse_extended("grid:\n  rows: 500\n  colums: 600\n"), "grid.colums", 6, 3, "unknown key"));
  EXPECT_TRUE(single_error(parse_extended("    mount: {z: 1.8, heading: 3}\n"), "sensors[0].mount.heading", 4, 21,
                           "unknown key"));
  EXPECT_TRUE(single_error(parse_extended("runtime:\n  threads:\n    - name: ingest\n      cpu: 2\n"),
                           "runtime.threads[0].cpu", 7, 7, "unknown key"));
}

TEST(ConfigLoader, WrongTypes) {
  EXPECT_TRUE(single_error(parse_extended("grid:\n  rows: many\n"), "grid.rows", 5, 9, "expected an integer"));
  EXPECT_TRUE(single_error(parse_extended("grid:\n  rows: 7.5\n"), "grid.rows", 5, 9, "expected an integer"));
  // A quoted number is a string in YAML, not a number.
  EXPECT_TRUE(single_error(parse("sensors:\n  - model: vlp16\n    port: \"2368\"\n"), "sensors[0].port", 3, 11,
                           "expected an integer"));
  EXPECT_TRUE(single_error(parse_extended("grid:\n  cell_m: fine\n"), "grid.cell_m", 5, 11, "expected a number"));
  EXPECT_TRUE(single_error(parse_extended("runtime:\n  lock_memory: yes\n"), "runtime.lock_memory", 5, 16,
                           "expected true or false"));
  EXPECT_TRUE(single_error(parse_extended("grid: [1, 2]\n"), "grid", 4, 7, "expected a map"));
  EXPECT_TRUE(single_error(parse_extended("    calibration: {file: x}\n"), "sensors[0].calibration", 4, 18,
                           "expected a string"));
  EXPECT_TRUE(single_error(parse("sensors: vlp16\n"), "sensors", 1, 10, "expected a list"));
  EXPECT_TRUE(single_error(parse("sensors:\n  - vlp16\n"), "sensors[0]", 2, 5, "expected a map"));
  EXPECT_TRUE(single_error(parse_extended("    allowed_sources: 10.0.0.1\n"), "sensors[0].allowed_sources", 4, 22,
                           "expected a list"));
  EXPECT_TRUE(single_error(parse_extended("    cut_angle: north\n"), "sensors[0].cut_angle", 4, 16,
                           "expected a number or null"));
  EXPECT_TRUE(single_error(parse_extended("perception:\n  fusion_lambda: .inf\n"), "perception.fusion_lambda", 5, 18,
                           "expected a number"));
}

TEST(ConfigLoader, MissingRequiredKeys) {
  EXPECT_TRUE(single_error(parse("grid:\n  rows: 1000\n"), "sensors", 0, 0, "missing required key"));
  EXPECT_TRUE(single_error(parse(""), "sensors", 0, 0, "missing required key"));
  EXPECT_TRUE(single_error(parse("sensors: []\n"), "sensors", 1, 10, "needs at least one entry"));
  // A missing key is located at the map that lacks it.
  EXPECT_TRUE(single_error(parse("sensors:\n  - id: left\n    port: 2368\n"), "sensors[0].model", 2, 5,
                           "missing required key"));
  EXPECT_TRUE(single_error(parse_extended("runtime:\n  threads:\n    - core: 3\n"), "runtime.threads[0].name", 6, 7,
                           "missing required key"));
}

struct RangeCase {
  const char* extra;  // appended to kOneSensor (line 4 onwards)
  const char* path;
  int line;
  int column;
};

class OutOfRange : public ::testing::TestWithParam<RangeCase> {};

TEST_P(OutOfRange, IsOneErrorAtTheValue) {
  const RangeCase& c = GetParam();
  EXPECT_TRUE(single_error(parse_extended(c.extra), c.path, c.line, c.column, "out of range")) << c.extra;
}

INSTANTIATE_TEST_SUITE_P(
    Config, OutOfRange,
    ::testing::Values(RangeCase{"    aux_port: 65536\n", "sensors[0].aux_port", 4, 15},
                      RangeCase{"    aux_port: -1\n", "sensors[0].aux_port", 4, 15},
                      RangeCase{"output:\n  port: 0\n", "output.port", 5, 9},
                      RangeCase{"output:\n  port: 70000\n", "output.port", 5, 9},
                      RangeCase{"pose_input:\n  port: 65536\n", "pose_input.port", 5, 9},
                      RangeCase{"    rpm: 299.9\n", "sensors[0].rpm", 4, 10},
                      RangeCase{"    rpm: 1201\n", "sensors[0].rpm", 4, 10},
                      RangeCase{"    cut_angle: 360\n", "sensors[0].cut_angle", 4, 16},
                      RangeCase{"    cut_angle: -0.5\n", "sensors[0].cut_angle", 4, 16},
                      RangeCase{"    receive_buffer_bytes: 0\n", "sensors[0].receive_buffer_bytes", 4, 27},
                      RangeCase{"grid:\n  rows: 0\n", "grid.rows", 5, 9},
                      RangeCase{"grid:\n  cols: -3\n", "grid.cols", 5, 9},
                      RangeCase{"grid:\n  cell_m: 0\n", "grid.cell_m", 5, 11},
                      RangeCase{"grid:\n  cell_m: 5.01\n", "grid.cell_m", 5, 11},
                      RangeCase{"grid:\n  vehicle_row: -1\n", "grid.vehicle_row", 5, 16},
                      RangeCase{"perception:\n  obstacle_spread_m: 0\n", "perception.obstacle_spread_m", 5, 22},
                      RangeCase{"perception:\n  point_ground_m: -0.1\n", "perception.point_ground_m", 5, 19},
                      RangeCase{"perception:\n  fusion_lambda: 0\n", "perception.fusion_lambda", 5, 18},
                      RangeCase{"perception:\n  posterior_min: 0\n", "perception.posterior_min", 5, 18},
                      RangeCase{"perception:\n  posterior_max: 1\n", "perception.posterior_max", 5, 18},
                      RangeCase{"runtime:\n  frames: 2\n", "runtime.frames", 5, 11},
                      RangeCase{"runtime:\n  threads:\n    - {name: ingest, priority: 100}\n",
                                "runtime.threads[0].priority", 6, 32},
                      RangeCase{"runtime:\n  threads:\n    - {name: ingest, core: -2}\n", "runtime.threads[0].core", 6,
                                28},
                      RangeCase{"runtime:\n  threads:\n    - {name: output, core: 1024}\n",
                                "runtime.threads[0].core", 6, 28},
                      RangeCase{"output:\n  multicast_ttl: 256\n", "output.multicast_ttl", 5, 18},
                      RangeCase{"output:\n  max_datagram_bytes: 255\n", "output.max_datagram_bytes", 5, 23},
                      RangeCase{"output:\n  max_datagram_bytes: 1473\n", "output.max_datagram_bytes", 5, 23},
                      RangeCase{"logging:\n  status_interval_s: 0\n", "logging.status_interval_s", 5, 22}));

TEST(ConfigLoader, RangeBoundsAreAccepted) {
  const LoadResult r = parse(
      "sensors:\n  - model: vlp16\n    port: 65535\n    aux_port: 1\n    rpm: 300\n    cut_angle: 0\n"
      "  - model: rs16\n    rpm: 1200\n    cut_angle: 359.99\n"
      "grid: {rows: 1, cols: 1, cell_m: 5, vehicle_row: 0, vehicle_col: 0}\n"
      "perception: {posterior_min: 0.01, posterior_max: 0.99, extremum_offset_near: 4, extremum_offset_far: 4}\n"
      "runtime:\n  frames: 3\n  threads:\n    - {name: ingest, core: -1, priority: 0}\n"
      "    - {name: output, core: 1023, priority: 99}\n"
      "output: {port: 1, multicast_ttl: 0, max_datagram_bytes: 256}\n"
      "logging: {status_interval_s: 0.001}\n");
  ASSERT_TRUE(r.ok()) << all(r);
  EXPECT_EQ(r.config.sensors[0].port, 65535);
  EXPECT_EQ(r.config.sensors[0].cut_angle_deg, 0.0);
  EXPECT_EQ(r.config.grid.cell_m, 5.0);
  EXPECT_EQ(r.config.runtime.threads[1].core, 1023);
  EXPECT_EQ(r.config.output.max_datagram_bytes, 256);
  EXPECT_TRUE(parse_extended("output: {multicast_ttl: 255, max_datagram_bytes: 1472}\n").ok());
}

TEST(ConfigLoader, RulesBetweenFields) {
  EXPECT_TRUE(single_error(parse_extended("grid:\n  rows: 100\n  vehicle_row: 100\n"), "grid.vehicle_row", 6, 16,
                           "outside the grid"));
  // The vehicle column keeps its default (250), which no longer fits: the error points at the grid map.
  EXPECT_TRUE(single_error(parse_extended("grid:\n  cols: 200\n"), "grid.vehicle_col", 5, 3, "outside the grid"));
  EXPECT_TRUE(single_error(parse_extended("perception:\n  posterior_min: 0.6\n  posterior_max: 0.5\n"),
                           "perception.posterior_max", 6, 18, "greater than posterior_min"));
  EXPECT_TRUE(single_error(parse_extended("perception:\n  extremum_offset_far: 2\n"), "perception.extremum_offset_far",
                           5, 24, "extremum_offset_near"));
  EXPECT_TRUE(single_error(parse_extended("    aux_port: 2368\n"), "sensors[0].aux_port", 4, 15, "same port"));
}

TEST(ConfigLoader, UnknownEnumNames) {
  EXPECT_TRUE(single_error(parse("sensors:\n  - model: vlp17\n"), "sensors[0].model", 2, 12, "unknown model 'vlp17'"));
  EXPECT_TRUE(single_error(parse_extended("    return: dual\n"), "sensors[0].return", 4, 13, "unknown return 'dual'"));
  EXPECT_TRUE(single_error(parse_extended("    time: gps\n"), "sensors[0].time", 4, 11, "unknown time 'gps'"));
  EXPECT_TRUE(single_error(parse_extended("perception:\n  fusion: vote4\n"), "perception.fusion", 5, 11,
                           "unknown fusion 'vote4'"));
  EXPECT_TRUE(single_error(parse_extended("logging:\n  level: verbose\n"), "logging.level", 5, 10,
                           "unknown log level 'verbose'"));
  EXPECT_TRUE(single_error(parse_extended("logging:\n  target: syslog\n"), "logging.target", 5, 11,
                           "unknown target 'syslog'"));
  EXPECT_TRUE(single_error(parse_extended("runtime:\n  threads:\n    - name: render\n"), "runtime.threads[0].name", 6,
                           13, "unknown thread 'render'"));
}

TEST(ConfigLoader, EveryKnownModelIsAccepted) {
  for (const std::string& model : known_models()) {
    const LoadResult r = parse("sensors:\n  - model: " + model + "\n");
    EXPECT_TRUE(r.ok()) << model << all(r);
  }
}

TEST(ConfigLoader, BadAddresses) {
  EXPECT_TRUE(single_error(parse_extended("    bind_address: 192.168.1.300\n"), "sensors[0].bind_address", 4, 19,
                           "not an IPv4 address"));
  EXPECT_TRUE(single_error(parse_extended("    bind_address: 10.1\n"), "sensors[0].bind_address", 4, 19,
                           "not an IPv4 address"));
  EXPECT_TRUE(single_error(parse_extended("    bind_address: 010.0.0.1\n"), "sensors[0].bind_address", 4, 19,
                           "not an IPv4 address"));
  EXPECT_TRUE(single_error(parse_extended("    bind_address: ''\n"), "sensors[0].bind_address", 4, 19,
                           "not an IPv4 address"));
  EXPECT_TRUE(single_error(parse_extended("    multicast_group: 10.0.0.1\n"), "sensors[0].multicast_group", 4, 22,
                           "not a multicast group"));
  EXPECT_TRUE(single_error(parse_extended("    allowed_sources: [10.0.0.1, lidar.local]\n"),
                           "sensors[0].allowed_sources[1]", 4, 33, "not an IPv4 address"));
  EXPECT_TRUE(single_error(parse_extended("    allowed_sources: [239.1.1.1]\n"), "sensors[0].allowed_sources[0]", 4,
                           23, "not a unicast sender"));
  EXPECT_TRUE(single_error(parse_extended("output:\n  destination: 0.0.0.0\n"), "output.destination", 5, 16,
                           "not a destination"));
  EXPECT_TRUE(single_error(parse_extended("output:\n  multicast_interface: eth0\n"), "output.multicast_interface", 5,
                           24, "not an IPv4 address"));
  EXPECT_TRUE(single_error(parse_extended("pose_input:\n  bind_address: 1.2.3.4.5\n"), "pose_input.bind_address", 5,
                           17, "not an IPv4 address"));
  const LoadResult good = parse_extended("    multicast_group: 239.255.0.1\n    allowed_sources: [192.168.1.201]\n"
                                         "output: {destination: 224.0.0.1, multicast_interface: 10.0.0.2}\n");
  ASSERT_TRUE(good.ok()) << all(good);
  EXPECT_EQ(good.config.sensors[0].allowed_sources, std::vector<std::string>{"192.168.1.201"});
}

TEST(ConfigLoader, DuplicateSensorIds) {
  const LoadResult r = parse("sensors:\n  - id: roof\n    model: vlp16\n  - id: roof\n    model: rs16\n");
  EXPECT_TRUE(single_error(r, "sensors[1].id", 4, 9, "duplicate sensor id 'roof' (also sensors[0])"));
  // A default id counts too; a defaulted id has no line of its own, so the entry is named.
  const LoadResult d = parse("sensors:\n  - model: rs16\n    id: sensor1\n  - model: vlp16\n");
  EXPECT_TRUE(single_error(d, "sensors[1].id", 4, 5, "duplicate sensor id 'sensor1'"));
}

TEST(ConfigLoader, DuplicateThreadsAndYamlKeys) {
  EXPECT_TRUE(single_error(parse_extended("runtime:\n  threads:\n    - name: ingest\n    - name: ingest\n"),
                           "runtime.threads[1].name", 7, 13, "duplicate thread 'ingest'"));
  EXPECT_TRUE(single_error(parse_extended("output:\n  port: 7400\n  port: 7401\n"), "output.port", 6, 3,
                           "duplicate key (first at line 5, column 3)"));
}

TEST(ConfigLoader, SyntaxErrorIsAnErrorValueWithPosition) {
  const LoadResult r = parse("sensors:\n  - model: [vlp16\n");
  ASSERT_EQ(r.errors.size(), 1u) << all(r);
  EXPECT_EQ(r.errors[0].line, 3);
  EXPECT_EQ(r.errors[0].column, 1);
  EXPECT_EQ(r.errors[0].key_path, "");
  EXPECT_NE(r.errors[0].reason.find("YAML syntax error"), std::string::npos);
  const LoadResult indent = parse("sensors:\n  - model: vlp16\n   port: 5\n");
  ASSERT_EQ(indent.errors.size(), 1u) << all(indent);
  EXPECT_EQ(indent.errors[0].line, 3);
  EXPECT_EQ(indent.errors[0].column, 4);
}

// yaml-cpp 0.7 LoadAll never returns on a stray top-level ',' (jbeder/yaml-cpp#1040); the loader must.
TEST(ConfigLoader, StrayCommaIsASyntaxErrorNotAHang) {
  EXPECT_TRUE(single_error(parse(",\n"), "", 1, 1, "YAML syntax error"));
  EXPECT_TRUE(single_error(parse("# a comment\n, sensors\n"), "", 2, 1, "YAML syntax error"));
}

TEST(ConfigLoader, DocumentShape) {
  EXPECT_TRUE(single_error(parse("- sensors\n"), "", 1, 1, "expected a map"));
  // Located at the "---" that starts the second document.
  EXPECT_TRUE(single_error(parse_extended("---\ngrid: {}\n"), "", 4, 1, "more than one YAML document"));
}

TEST(ConfigLoader, AllErrorsOfOneFileInOneRunInFileOrder) {
  const LoadResult r = parse(
      "sensors:\n"                 // 1
      "  - model: vlp16\n"         // 2
      "    colour: red\n"          // 3  unknown key
      "    port: 99999\n"          // 4  out of range
      "  - id: b\n"                // 5  missing model (map starts at 5:5)
      "    return: dual\n"         // 6  bad enum
      "grid:\n"                    // 7
      "  cell_m: 0\n"              // 8  out of range
      "output:\n"                  // 9
      "  destination: 300.0.0.1\n" // 10 bad address
      "logging:\n"                 // 11
      "  level: loud\n");          // 12 bad log level
  ASSERT_EQ(r.errors.size(), 7u) << all(r);
  const std::vector<std::pair<std::string, int>> expected{
      {"sensors[0].colour", 3}, {"sensors[0].port", 4},     {"sensors[1].model", 5}, {"sensors[1].return", 6},
      {"grid.cell_m", 8},       {"output.destination", 10}, {"logging.level", 12}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r.errors[i].key_path, expected[i].first) << all(r);
    EXPECT_EQ(r.errors[i].line, expected[i].second) << all(r);
    EXPECT_EQ(r.errors[i].file, kFile);
  }
}

TEST(ConfigLoader, OptionalValuesAndDefaults) {
  const LoadResult r = parse(
      "sensors:\n  - model: vlp16\n    mount: {x: 1.5, y: -0.25, z: 1.8, roll: 0.5, pitch: -1, yaw: 90}\n"
      "    cut_angle: 180\n  - model: rs16\n    mount: null\n    cut_angle: ~\n    calibration:\n"
      "runtime:\n  threads:\n    - {name: perception, core: 3, priority: 45}\n");
  ASSERT_TRUE(r.ok()) << all(r);
  const SensorConfig& a = r.config.sensors[0];
  ASSERT_TRUE(a.mount.has_value());
  EXPECT_EQ(a.mount->x_m, 1.5);
  EXPECT_EQ(a.mount->y_m, -0.25);
  EXPECT_EQ(a.mount->z_m, 1.8);
  EXPECT_EQ(a.mount->yaw_deg, 90.0);
  EXPECT_EQ(a.cut_angle_deg, 180.0);
  const SensorConfig& b = r.config.sensors[1];
  EXPECT_FALSE(b.mount.has_value());
  EXPECT_FALSE(b.cut_angle_deg.has_value());
  EXPECT_EQ(b.calibration, "");
  EXPECT_EQ(a.id, "sensor0");
  EXPECT_EQ(b.id, "sensor1");
  // The listed thread keeps its values; the ones not listed get their defaults.
  const std::vector<StageThread> threads{{"perception", 3, 45}, {"ingest", 0, 50}, {"perception-lane", 0, 40},
                                         {"output", 1, 30}};
  EXPECT_EQ(r.config.runtime.threads, threads);
}

TEST(ConfigLoader, EmptyThreadListGetsTheDefaultPlacement) {
  const LoadResult r = parse_extended("runtime:\n  threads: []\n");
  ASSERT_TRUE(r.ok()) << all(r);
  const std::vector<StageThread> threads{{"ingest", 0, 50}, {"perception", 1, 40}, {"perception-lane", 0, 40},
                                         {"output", 1, 30}};
  EXPECT_EQ(r.config.runtime.threads, threads);
}

TEST(ConfigLoader, ErrorText) {
  const ConfigError e{"drivabled.yaml", 3, 5, "sensors[0].colour", "unknown key"};
  EXPECT_EQ(e.to_string(), "drivabled.yaml:3:5: sensors[0].colour: unknown key");
  const ConfigError missing{"drivabled.yaml", 0, 0, "sensors", "missing required key"};
  EXPECT_EQ(missing.to_string(), "drivabled.yaml: sensors: missing required key");
}

TEST(ConfigLoader, UnreadableFile) {
  const LoadResult r = load_config_file("/nonexistent/drivabled.yaml");
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].file, "/nonexistent/drivabled.yaml");
  EXPECT_EQ(r.errors[0].line, 0);
  EXPECT_NE(r.errors[0].reason.find("cannot read"), std::string::npos);
}

}  // namespace
}  // namespace drivable::config
