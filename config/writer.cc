// Config -> YAML text with every key present, in schema order; parse_config() reads it back to an equal Config.
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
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

// Block style, two spaces per level; list entries of maps as "- key: value" with the rest aligned under it.
class Writer {
 public:
  explicit Writer(int indent) : pad_(static_cast<std::size_t>(indent), ' ') {}
  [[nodiscard]] const std::string& text() const { return out_; }

  template <std::integral T>
  void integer(std::string_view key, const T& value, const IntRule&) {
    line(key, std::to_string(static_cast<long long>(value)));
  }
  void real(std::string_view key, const double& value, const RealRule&) { line(key, schema::format_real(value)); }
  void optional_real(std::string_view key, const std::optional<double>& value, const RealRule&) {
    line(key, value ? schema::format_real(*value) : "null");
  }
  void flag(std::string_view key, const bool& value) { line(key, value ? "true" : "false"); }
  void text(std::string_view key, const std::string& value, const TextRule&) { line(key, schema::quote(value)); }
  void address(std::string_view key, const std::string& value, AddressRule) { line(key, schema::quote(value)); }
  void addresses(std::string_view key, const std::vector<std::string>& values, AddressRule) {
    std::string flow = "[";
    for (std::size_t i = 0; i < values.size(); ++i) flow += (i > 0 ? ", " : "") + schema::quote(values[i]);
    line(key, flow + "]");
  }
  template <class E, std::size_t N>
  void choice(std::string_view key, const E& value, const std::array<EnumName<E>, N>& names) {
    line(key, std::string(schema::name_of(value, names)));
  }
  template <class S>
  void section(std::string_view key, const S& value) {
    out_ += pad_;
    out_ += key;
    out_ += ":\n";
    Writer inner(static_cast<int>(pad_.size()) + 2);
    schema::describe(inner, value);
    out_ += inner.text();
  }
  template <class S>
  void optional_section(std::string_view key, const std::optional<S>& value) {
    if (value) {
      section(key, *value);
    } else {
      line(key, "null");
    }
  }
  template <class S>
  void list(std::string_view key, const std::vector<S>& values, const ListRule&) {
    if (values.empty()) return line(key, "[]");
    out_ += pad_;
    out_ += key;
    out_ += ":\n";
    for (const S& value : values) {
      Writer item(0);
      schema::describe(item, value);
      std::istringstream lines(item.text());
      bool first = true;
      for (std::string l; std::getline(lines, l); first = false) out_ += pad_ + (first ? "  - " : "    ") + l + "\n";
    }
  }

 private:
  void line(std::string_view key, const std::string& value) {
    out_ += pad_;
    out_ += key;
    out_ += ": ";
    out_ += value;
    out_ += '\n';
  }

  std::string pad_;
  std::string out_;
};

}  // namespace

std::string to_yaml(const Config& config) {
  Config effective = config;
  apply_defaults(effective);
  Writer writer(0);
  schema::describe(writer, effective);
  const std::string header = "# Effective configuration (defaults filled in) of " + schema::quote(config.source_file);
  return header + "\n" + writer.text();
}

}  // namespace drivable::config
