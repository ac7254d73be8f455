// Turns the command line into the configuration the daemon runs with: the file (or the --sensor defaults),
// then the command-line overrides, then validation. Setup code.
#pragma once

#include <string>
#include <vector>

#include "config/config.h"
#include "config/loader.h"
#include "daemon/cli.h"

namespace drivable::daemon {

inline constexpr const char* kDefaultConfigPath = "/etc/drivable/drivabled.yaml";

struct ResolvedConfig {
  config::Config config;
  std::vector<config::ConfigError> errors;  // non-empty: print them all and exit kExitConfig
  [[nodiscard]] bool ok() const noexcept { return errors.empty(); }
};

ResolvedConfig resolve_config(const CliOptions& options);

// "X,Y,Z,ROLL,PITCH,YAW" (metres, degrees) -> pose; false when malformed.
bool parse_mount(const std::string& text, config::Pose& pose);
// "ingest=0,perception=1" -> sets the cores of those threads; false when malformed or a name is unknown.
bool apply_core_overrides(const std::string& text, config::Config& config);

}  // namespace drivable::daemon
