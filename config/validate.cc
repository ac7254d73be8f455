// Checks a Config built in code against the same schema rules the loader applies, plus the rules between
// fields (cross_check, shared with the loader), and fills the defaults that depend on other values.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "config/loader.h"
#include "config/schema.h"

namespace drivable::config {
namespace {

using schema::AddressRule;
using schema::EnumName;
using schema::IntRule;
using schema::ListRule;
using schema::RealRule;
using schema::TextRule;

// Visitor over a const Config: each field against its rule, errors by key path (no line: nothing was read).
class Checker {
 public:
  explicit Checker(std::vector<ConfigError>& errors) : errors_(errors) {}

  template <std::integral T>
  void integer(std::string_view key, const T& value, const IntRule& rule) {
    report(key, schema::check(static_cast<long long>(value), rule));
  }
  void real(std::string_view key, const double& value, const RealRule& rule) {
    report(key, schema::check(value, rule));
  }
  void optional_real(std::string_view key, const std::optional<double>& value, const RealRule& rule) {
    if (value) report(key, schema::check(*value, rule));
  }
  void flag(std::string_view, const bool&) {}
  void text(std::string_view key, const std::string& value, const TextRule& rule) {
    if (rule.required && value.empty()) return report(key, "missing required key");
    report(key, schema::check(value, rule));
  }
  void address(std::string_view key, const std::string& value, AddressRule rule) {
    report(key, schema::check(value, rule));
  }
  void addresses(std::string_view key, const std::vector<std::string>& values, AddressRule rule) {
    const std::string list = schema::child_path(path_, key);
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (auto why = schema::check(values[i], rule)) {
        errors_.push_back(ConfigError{{}, 0, 0, schema::item_path(list, i), std::move(*why)});
      }
    }
  }
  template <class E, std::size_t N>
  void choice(std::string_view, const E&, const std::array<EnumName<E>, N>&) {}  // an enum cannot hold a bad name

  template <class S>
  void section(std::string_view key, const S& value) {
    nested(schema::child_path(path_, key), value);
  }
  template <class S>
  void optional_section(std::string_view key, const std::optional<S>& value) {
    if (value) section(key, *value);
  }
  template <class S>
  void list(std::string_view key, const std::vector<S>& values, const ListRule& rule) {
    const std::string list = schema::child_path(path_, key);
    if (rule.required && values.empty()) errors_.push_back(ConfigError{{}, 0, 0, list, "needs at least one entry"});
    for (std::size_t i = 0; i < values.size(); ++i) nested(schema::item_path(list, i), values[i]);
  }

 private:
  template <class S>
  void nested(std::string path, const S& value) {
    std::swap(path, path_);
    schema::describe(*this, value);
    std::swap(path, path_);
  }

  void report(std::string_view key, std::optional<std::string> why) {
    if (why) errors_.push_back(ConfigError{{}, 0, 0, schema::child_path(path_, key), std::move(*why)});
  }

  std::vector<ConfigError>& errors_;
  std::string path_;
};

void add(std::vector<ConfigError>& errors, std::string path, std::string reason) {
  errors.push_back(ConfigError{{}, 0, 0, std::move(path), std::move(reason)});
}

std::vector<StageThread> default_threads() {
  // Ingest alone on core 0 so packet reception is never delayed by perception; output is light and shares
  // core 1 below perception's priority. The perception lane (docs/runtime.md, "Lanes") runs the reachable stage
  // beside road on the ingest core, which is nearly idle while a scan is perceived, below ingest's priority.
  return {StageThread{"ingest", 0, 50}, StageThread{"perception", 1, 40}, StageThread{"perception-lane", 0, 40},
          StageThread{"output", 1, 30}};
}

}  // namespace

namespace schema {

std::vector<ConfigError> cross_check(const Config& config) {
  std::vector<ConfigError> errors;
  const GridConfig& g = config.grid;
  if (g.vehicle_row >= g.rows) {
    add(errors, "grid.vehicle_row",
        fmt::format("vehicle cell outside the grid: row {} not in 0..{}", g.vehicle_row, g.rows - 1));
  }
  if (g.vehicle_col >= g.cols) {
    add(errors, "grid.vehicle_col",
        fmt::format("vehicle cell outside the grid: column {} not in 0..{}", g.vehicle_col, g.cols - 1));
  }
  const PerceptionConfig& p = config.perception;
  if (!(p.posterior_min < p.posterior_max)) {
    add(errors, "perception.posterior_max",
        fmt::format("must be greater than posterior_min ({})", format_real(p.posterior_min)));
  }
  if (p.extremum_offset_far < p.extremum_offset_near) {
    add(errors, "perception.extremum_offset_far",
        fmt::format("must not be smaller than extremum_offset_near ({})", p.extremum_offset_near));
  }
  for (std::size_t i = 0; i < config.sensors.size(); ++i) {
    const SensorConfig& s = config.sensors[i];
    for (std::size_t j = 0; j < i; ++j) {
      if (!s.id.empty() && config.sensors[j].id == s.id) {
        add(errors, item_path("sensors", i) + ".id",
            fmt::format("duplicate sensor id '{}' (also sensors[{}])", s.id, j));
        break;
      }
    }
    if (s.port != 0 && s.aux_port == s.port) {
      add(errors, item_path("sensors", i) + ".aux_port", fmt::format("same port as the data port ({})", s.port));
    }
  }
  const auto& threads = config.runtime.threads;
  for (std::size_t i = 0; i < threads.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (!threads[i].name.empty() && threads[j].name == threads[i].name) {
        add(errors, item_path("runtime.threads", i) + ".name",
            fmt::format("duplicate thread '{}' (also runtime.threads[{}])", threads[i].name, j));
        break;
      }
    }
  }
  return errors;
}

}  // namespace schema

void apply_defaults(Config& config) {
  for (std::size_t i = 0; i < config.sensors.size(); ++i) {
    if (config.sensors[i].id.empty()) config.sensors[i].id = "sensor" + std::to_string(i);
  }
  for (const StageThread& fallback : default_threads()) {
    bool listed = false;
    for (const StageThread& t : config.runtime.threads) listed = listed || t.name == fallback.name;
    if (!listed) config.runtime.threads.push_back(fallback);
  }
}

std::vector<ConfigError> validate(const Config& config) {
  Config effective = config;
  apply_defaults(effective);
  std::vector<ConfigError> errors;
  Checker checker(errors);
  schema::describe(checker, effective);
  for (ConfigError& e : schema::cross_check(effective)) errors.push_back(std::move(e));
  for (ConfigError& e : errors) e.file = config.source_file;
  return errors;
}

}  // namespace drivable::config
