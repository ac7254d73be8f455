// SIGHUP classification: which changed keys cannot be applied to a running daemon.
// Live: perception.* (stages take them through Stage::reconfigure between scans) and logging.level.
// Everything else sizes buffers, binds sockets or places threads at start-up, so it needs a restart.
#include <algorithm>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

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

// Every key path with its value printed as text. A list of maps also gets an entry of its own (its length),
// and a mounting pose is one value: so "sensors" or "sensors[0].mount" is reported rather than each part.
class Flattener {
 public:
  using Values = std::map<std::string, std::string>;
  explicit Flattener(Values& values) : values_(values) {}

  template <std::integral T>
  void integer(std::string_view key, const T& value, const IntRule&) {
    put(key, std::to_string(static_cast<long long>(value)));
  }
  void real(std::string_view key, const double& value, const RealRule&) { put(key, schema::format_real(value)); }
  void optional_real(std::string_view key, const std::optional<double>& value, const RealRule&) {
    put(key, value ? schema::format_real(*value) : "null");
  }
  void flag(std::string_view key, const bool& value) { put(key, value ? "true" : "false"); }
  void text(std::string_view key, const std::string& value, const TextRule&) { put(key, value); }
  void address(std::string_view key, const std::string& value, AddressRule) { put(key, value); }
  void addresses(std::string_view key, const std::vector<std::string>& values, AddressRule) {
    std::string joined;
    for (const auto& v : values) joined += v + " ";
    put(key, joined);
  }
  template <class E, std::size_t N>
  void choice(std::string_view key, const E& value, const std::array<EnumName<E>, N>& names) {
    put(key, std::string(schema::name_of(value, names)));
  }
  template <class S>
  void section(std::string_view key, const S& value) {
    nested(schema::child_path(path_, key), value);
  }
  template <class S>
  void optional_section(std::string_view key, const std::optional<S>& value) {
    if (!value) return put(key, "null");
    Values parts;
    Flattener inner(parts);
    schema::describe(inner, *value);
    std::string joined;
    for (const auto& [k, v] : parts) joined += k + "=" + v + " ";
    put(key, joined);
  }
  template <class S>
  void list(std::string_view key, const std::vector<S>& values, const ListRule&) {
    const std::string list = schema::child_path(path_, key);
    values_[list] = std::to_string(values.size()) + " entries";
    for (std::size_t i = 0; i < values.size(); ++i) nested(schema::item_path(list, i), values[i]);
  }

 private:
  template <class S>
  void nested(std::string path, const S& value) {
    std::swap(path, path_);
    schema::describe(*this, value);
    std::swap(path, path_);
  }
  void put(std::string_view key, std::string value) { values_[schema::child_path(path_, key)] = std::move(value); }

  Values& values_;
  std::string path_;
};

Flattener::Values flatten(const Config& config) {
  Config effective = config;
  apply_defaults(effective);
  Flattener::Values values;
  Flattener flattener(values);
  schema::describe(flattener, effective);
  return values;
}

bool changes_live(const std::string& path) { return path.starts_with("perception.") || path == "logging.level"; }

// "sensors[1].port" lies inside "sensors"; "sensors_x" would not.
bool inside(const std::string& path, const std::string& outer) {
  if (path.size() <= outer.size() || !path.starts_with(outer)) return false;
  return path[outer.size()] == '.' || path[outer.size()] == '[';
}

// Changed keys, each list whose length changed named once rather than with every key of its added or removed
// entries; `live` selects the keys that may change on a running daemon or those that may not.
std::vector<std::string> changed_keys(const Config& running, const Config& reloaded, bool live) {
  const auto before = flatten(running);
  const auto after = flatten(reloaded);
  std::vector<std::string> changed;
  const auto note = [&](const std::string& path) {
    if (changes_live(path) == live) changed.push_back(path);
  };
  for (const auto& [path, value] : before) {
    const auto it = after.find(path);
    if (it == after.end() || it->second != value) note(path);
  }
  for (const auto& [path, value] : after) {
    if (!before.contains(path)) note(path);
  }
  std::vector<std::string> reported;
  for (const auto& path : changed) {
    bool covered = false;
    for (const auto& outer : changed) covered = covered || inside(path, outer);
    if (!covered) reported.push_back(path);
  }
  std::sort(reported.begin(), reported.end());
  return reported;
}

}  // namespace

std::vector<std::string> restart_required_changes(const Config& running, const Config& reloaded) {
  return changed_keys(running, reloaded, false);
}

std::vector<std::string> changed_live_keys(const Config& running, const Config& reloaded) {
  return changed_keys(running, reloaded, true);
}

}  // namespace drivable::config
