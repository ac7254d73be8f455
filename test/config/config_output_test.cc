// to_yaml() round trip, validate() on configurations built in code, and default_config_for_sensor().
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/loader.h"

namespace drivable::config {
namespace {

std::string all(const std::vector<ConfigError>& errors) {
  std::string out;
  for (const auto& e : errors) out += "\n  " + e.to_string();
  return out;
}

// Every field away from its default, with text that needs quoting and doubles that print with many digits.
Config unusual_config() {
  Config c;
  c.source_file = "unusual.yaml";
  SensorConfig a;
  a.id = "roof \"left\": #1 \\ end";
  a.model = "vls128";
  a.bind_address = "192.168.1.10";
  a.port = 2370;
  a.aux_port = 65535;
  a.multicast_group = "239.1.2.3";
  a.allowed_sources = {"192.168.1.201", "192.168.1.202"};
  a.receive_buffer_bytes = 16 * 1024 * 1024;
  a.calibration = "/etc/drivable/vls 128.yaml";
  a.mount = Pose{1.25, -0.3, 1.95, 0.1 + 0.2, -1.5, 179.999};
  a.return_choice = ReturnChoice::kLast;
  a.time_policy = TimePolicy::kSensor;
  a.rpm = 1200.0;
  a.cut_angle_deg = 359.5;
  a.min_range_m = 1.0 / 3.0;
  SensorConfig b;
  b.id = "123";  // reads back as text, not as a number
  b.model = "c32w";
  b.return_choice = ReturnChoice::kFirst;
  c.sensors = {a, b};
  c.grid = GridConfig{1001, 777, 0.125, 3, 776};
  PerceptionConfig& p = c.perception;
  p.obstacle_spread_m = 0.2;
  p.ground_height_limit_m = 4.0;
  p.low_point_band_m = 0.07;
  p.point_ground_m = 0.12;
  p.extremum_offset_near = 2;
  p.extremum_offset_far = 9;
  p.angle_smoothness = 0.8;
  p.distance_smoothness_factor = 1.5;
  p.smoothness_neighbours = 8;
  p.min_road_component = 150;
  p.blind_radius_margin_m = 0.0;
  p.obstacle_closing_m = 2.0;
  p.fusion = FusionMethod::kVote3;
  p.fusion_lambda = 1.5e-3;
  p.posterior_min = 0.05;
  p.posterior_max = 0.95;
  p.posterior_window = 7;
  p.estimate_mount = false;
  c.runtime.frames = 9;
  c.runtime.threads = {{"output", -1, 0}, {"ingest", 2, 70}, {"perception", 3, 60}, {"perception-lane", 2, 55}};
  c.runtime.lock_memory = false;
  c.output = OutputConfig{"224.0.0.251", 9000, 4, "10.0.0.2", true, true, 1400};
  c.pose_input = PoseInputConfig{"127.0.0.1", 7500};
  c.logging = LoggingConfig{"debug", LogTarget::kJournal, 0.25};
  return c;
}

TEST(ConfigOutput, RoundTripOfAnUnusualConfiguration) {
  const Config original = unusual_config();
  ASSERT_TRUE(validate(original).empty()) << all(validate(original));
  const std::string text = to_yaml(original);
  const LoadResult back = parse_config(text, original.source_file);
  ASSERT_TRUE(back.ok()) << all(back.errors) << "\n" << text;
  EXPECT_EQ(back.config, original) << text;
  EXPECT_EQ(to_yaml(back.config), text);
}

TEST(ConfigOutput, RoundTripOfTheDefaultsFillsThemIn) {
  const Config original = default_config_for_sensor("rs-helios", "");
  const LoadResult back = parse_config(to_yaml(original), original.source_file);
  ASSERT_TRUE(back.ok()) << all(back.errors);
  EXPECT_EQ(back.config, original);
  // Every key is spelled out: a file with only the sensor would otherwise parse the same.
  const std::string text = to_yaml(original);
  for (const char* key : {"cut_angle: null", "mount: null", "allowed_sources: []", "multicast_group: \"\"",
                          "estimate_mount: true", "status_interval_s: 5", "- name: \"ingest\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key << "\n" << text;
  }
}

TEST(ConfigOutput, DefaultConfigForSensor) {
  const Config c = default_config_for_sensor("rs-bpearl", "/tmp/bpearl.csv");
  ASSERT_EQ(c.sensors.size(), 1u);
  EXPECT_EQ(c.sensors[0].model, "rs-bpearl");
  EXPECT_EQ(c.sensors[0].calibration, "/tmp/bpearl.csv");
  EXPECT_EQ(c.sensors[0].id, "sensor0");
  EXPECT_EQ(c.runtime.threads.size(), 4u);  // ingest, perception, perception-lane, output
  EXPECT_EQ(c.grid, GridConfig{});
  EXPECT_EQ(c.perception, PerceptionConfig{});
  EXPECT_TRUE(validate(c).empty()) << all(validate(c));
}

TEST(ConfigOutput, ValidateFindsWhatTheLoaderWouldAndGivesNoLine) {
  Config c = default_config_for_sensor("vlp99", "");
  c.sensors[0].rpm = 100.0;
  c.sensors[0].allowed_sources = {"10.0.0.1", "10.0.0"};
  c.grid.rows = 200;  // the default vehicle_row 250 now lies outside
  c.perception.posterior_min = 0.95;
  c.output.destination = "0.0.0.0";
  c.logging.level = "chatty";
  c.runtime.threads.push_back(StageThread{"ingest", 0, 10});
  const std::vector<ConfigError> errors = validate(c);
  std::vector<std::string> paths;
  for (const auto& e : errors) {
    paths.push_back(e.key_path);
    EXPECT_EQ(e.line, 0);
    EXPECT_EQ(e.file, "<defaults>");
  }
  const std::vector<std::string> expected{"sensors[0].model",         "sensors[0].allowed_sources[1]",
                                          "sensors[0].rpm",           "output.destination",
                                          "logging.level",            "grid.vehicle_row",
                                          "perception.posterior_max", "runtime.threads[4].name"};
  EXPECT_EQ(paths, expected) << all(errors);
}

TEST(ConfigOutput, ValidateNeedsASensorWithAModel) {
  Config empty;
  const auto errors = validate(empty);
  ASSERT_EQ(errors.size(), 1u) << all(errors);
  EXPECT_EQ(errors[0].key_path, "sensors");
  Config nameless = default_config_for_sensor("", "");
  const auto missing = validate(nameless);
  ASSERT_EQ(missing.size(), 1u) << all(missing);
  EXPECT_EQ(missing[0].key_path, "sensors[0].model");
  EXPECT_EQ(missing[0].reason, "missing required key");
}

}  // namespace
}  // namespace drivable::config
