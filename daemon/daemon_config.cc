#include "daemon/daemon_config.h"

#include <charconv>
#include <sstream>

namespace drivable::daemon {
namespace {

config::ConfigError cli_error(const std::string& option, const std::string& reason) {
  config::ConfigError e;
  e.file = "<command line>";
  e.key_path = option;
  e.reason = reason;
  return e;
}

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, sep)) parts.push_back(item);
  return parts;
}

}  // namespace

bool parse_mount(const std::string& text, config::Pose& pose) {
  const auto parts = split(text, ',');
  if (parts.size() != 6) return false;
  double v[6];
  for (std::size_t i = 0; i < 6; ++i) {
    try {
      std::size_t used = 0;
      v[i] = std::stod(parts[i], &used);
      if (used != parts[i].size()) return false;
    } catch (const std::exception&) {
      return false;
    }
  }
  pose = config::Pose{v[0], v[1], v[2], v[3], v[4], v[5]};
  return true;
}

bool apply_core_overrides(const std::string& text, config::Config& config) {
  for (const auto& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos) return false;
    const std::string name = item.substr(0, eq);
    int core = 0;
    const auto* first = item.data() + eq + 1;
    const auto* last = item.data() + item.size();
    auto [ptr, ec] = std::from_chars(first, last, core);
    if (ec != std::errc() || ptr != last) return false;
    bool found = false;
    for (auto& t : config.runtime.threads) {
      if (t.name == name) {
        t.core = core;
        found = true;
      }
    }
    if (!found) return false;
  }
  return true;
}

ResolvedConfig resolve_config(const CliOptions& options) {
  ResolvedConfig out;
  if (!options.sensor_model.empty()) {
    out.config = config::default_config_for_sensor(options.sensor_model, options.calibration);
    if (!options.mount.empty()) {
      config::Pose pose;
      if (!parse_mount(options.mount, pose)) {
        out.errors.push_back(cli_error("--mount", "expected X,Y,Z,ROLL,PITCH,YAW (metres, degrees)"));
      } else {
        out.config.sensors.front().mount = pose;
      }
    }
  } else {
    const std::string path = options.config_path.empty() ? kDefaultConfigPath : options.config_path;
    auto loaded = config::load_config_file(path);
    if (!loaded.ok()) {
      out.errors = std::move(loaded.errors);
      return out;
    }
    out.config = std::move(loaded.config);
  }
  if (!options.log_level.empty()) out.config.logging.level = options.log_level;
  if (!options.cores.empty() && !apply_core_overrides(options.cores, out.config)) {
    out.errors.push_back(cli_error("--cores", "expected NAME=CORE[,NAME=CORE...] with names ingest, perception, output"));
  }
  for (auto& e : config::validate(out.config)) out.errors.push_back(std::move(e));
  return out;
}

}  // namespace drivable::daemon
