// The shipped config/drivabled.yaml: loads cleanly, states the struct defaults, spells out every key,
// and every key is documented in docs/configuration.md.
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "config/loader.h"
#include "test/support/test_paths.h"

namespace drivable::config {
namespace {

std::string shipped_path() { return (test::source_dir() / "config" / "drivabled.yaml").string(); }

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string all(const LoadResult& r) {
  std::string out;
  for (const auto& e : r.errors) out += "\n  " + e.to_string();
  return out;
}

// Key paths of the leaves of a YAML tree, read with yaml-cpp directly (not with the loader under test).
void collect_leaves(const YAML::Node& node, const std::string& path, std::set<std::string>& out) {
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      collect_leaves(it->second, path.empty() ? it->first.Scalar() : path + "." + it->first.Scalar(), out);
    }
  } else if (node.IsSequence() && node.size() > 0 && node[0].IsMap()) {
    for (std::size_t i = 0; i < node.size(); ++i) collect_leaves(node[i], path + "[" + std::to_string(i) + "]", out);
  } else {
    out.insert(path);
  }
}

std::set<std::string> leaves(const std::string& yaml) {
  std::set<std::string> out;
  collect_leaves(YAML::Load(yaml), "", out);
  return out;
}

// "sensors[0].mount.x" -> "sensors[].mount.x", the spelling used in docs/configuration.md.
std::string without_indices(const std::string& path) {
  std::string out;
  bool in_index = false;
  for (const char ch : path) {
    if (ch == '[') in_index = true;
    if (!in_index || ch == '[' || ch == ']') out += ch;
    if (ch == ']') in_index = false;
  }
  return out;
}

TEST(ShippedConfig, LoadsWithoutErrors) {
  const LoadResult r = load_config_file(shipped_path());
  EXPECT_TRUE(r.ok()) << all(r);
  EXPECT_TRUE(validate(r.config).empty());
}

TEST(ShippedConfig, ValuesAreTheStructDefaults) {
  const LoadResult r = load_config_file(shipped_path());
  ASSERT_TRUE(r.ok()) << all(r);
  const Config& c = r.config;
  EXPECT_EQ(c.grid, GridConfig{});
  EXPECT_EQ(c.perception, PerceptionConfig{});
  EXPECT_EQ(c.output, OutputConfig{});
  EXPECT_EQ(c.pose_input, PoseInputConfig{});
  EXPECT_EQ(c.logging, LoggingConfig{});
  EXPECT_EQ(c.runtime.frames, RuntimeConfig{}.frames);
  EXPECT_EQ(c.runtime.lock_memory, RuntimeConfig{}.lock_memory);
  Config defaults;
  apply_defaults(defaults);
  EXPECT_EQ(c.runtime.threads, defaults.runtime.threads);

  // The one example sensor: a VLP-16 on 0.0.0.0:2368 mounted 1.8 m up, everything else at its default.
  ASSERT_EQ(c.sensors.size(), 1u);
  SensorConfig expected;
  expected.id = "sensor0";
  expected.model = "vlp16";
  expected.port = 2368;
  expected.mount = Pose{};
  expected.mount->z_m = 1.8;
  EXPECT_EQ(c.sensors[0], expected);
  EXPECT_EQ(c.sensors[0].bind_address, "0.0.0.0");
}

TEST(ShippedConfig, SpellsOutEveryKey) {
  const std::string text = read(shipped_path());
  const LoadResult r = parse_config(text, shipped_path());
  ASSERT_TRUE(r.ok()) << all(r);
  EXPECT_EQ(leaves(text), leaves(to_yaml(r.config)));
}

TEST(ShippedConfig, EveryKeyIsDocumented) {
  const std::string doc = read((test::source_dir() / "docs" / "configuration.md").string());
  ASSERT_FALSE(doc.empty()) << "docs/configuration.md missing";
  // Both spellings of the mount: null (one key) and a pose (six keys).
  const LoadResult shipped = load_config_file(shipped_path());
  std::set<std::string> keys = leaves(to_yaml(shipped.config));
  keys.merge(leaves(to_yaml(default_config_for_sensor("vlp16", ""))));
  std::set<std::string> generic;
  for (const auto& k : keys) generic.insert(without_indices(k));
  EXPECT_GT(generic.size(), 60u);
  for (const auto& k : generic) EXPECT_NE(doc.find("`" + k + "`"), std::string::npos) << k << " is not documented";
}

TEST(ShippedConfig, KnownModelsAreTheSupportedList) {
  const std::vector<std::string> expected{"vlp16",   "vlp16-hires", "vlp32c",    "hdl32e",        "hdl64e-s2",
                                          "hdl64e-s3", "vls128",    "rs16",      "rs32",          "rs-helios",
                                          "rs-helios-16p", "rs-ruby", "rs-bpearl", "c16-v3",        "c16-v4",
                                          "c32-v3",  "c32-v4",      "c32w"};
  EXPECT_EQ(known_models(), expected);
}

}  // namespace
}  // namespace drivable::config
