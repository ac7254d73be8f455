// Reads, validates and prints the configuration. Setup code: may allocate, never runs on the hot path.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "config/config.h"

namespace drivable::config {

// One problem in a configuration file, located where yaml-cpp saw it (1-based line and column). A missing key
// is located at the map that lacks it; a missing top-level key, and a problem with no place in a file, at line 0.
struct ConfigError {
  std::string file;
  int line = 0;
  int column = 0;
  std::string key_path;  // e.g. "sensors[0].colour"
  std::string reason;    // e.g. "unknown key"

  [[nodiscard]] std::string to_string() const;  // "file:line:column: key_path: reason"
};

struct LoadResult {
  Config config;
  std::vector<ConfigError> errors;  // every problem found in one pass, not just the first
  [[nodiscard]] bool ok() const noexcept { return errors.empty(); }
};

// Parses the YAML text of `file_name`; all errors are collected (unknown keys, wrong types, missing required
// keys, out-of-range values, bad enum names, bad addresses).
LoadResult parse_config(std::string_view yaml_text, const std::string& file_name);
LoadResult load_config_file(const std::string& path);

// A configuration with every default and one sensor of `model` (used by --replay --sensor).
Config default_config_for_sensor(const std::string& model, const std::string& calibration);

// Fills the defaults that depend on other values: sensor ids "sensor<N>" (N = index in sensors) and, for each
// stage thread not listed, its default placement (ingest core 0 prio 50, perception core 1 prio 40,
// output core 1 prio 30). parse_config() and default_config_for_sensor() have applied it already.
void apply_defaults(Config& config);

// Validates a Config built in code (the same range checks as the loader); errors carry no line.
std::vector<ConfigError> validate(const Config& config);

// The effective configuration as YAML, every key present with defaults filled in.
std::string to_yaml(const Config& config);

// Names the keys whose values differ between `running` and `reloaded` and cannot change without a restart
// (everything except the perception thresholds and the logging level). Empty = the reload may be applied live.
std::vector<std::string> restart_required_changes(const Config& running, const Config& reloaded);

// The other half: changed keys that may be applied live (perception.*, logging.level), sorted, for the log.
std::vector<std::string> changed_live_keys(const Config& running, const Config& reloaded);

// Model identifiers the configuration accepts (kept in step with drivers/common/model_registry.h by a test).
const std::vector<std::string>& known_models();

}  // namespace drivable::config
