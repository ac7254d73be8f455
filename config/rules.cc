// The per-field rules of config/schema.h: ranges, name lists, IPv4 addresses, and how scalars are printed.
#include <array>
#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "config/schema.h"

namespace drivable::config::schema {
namespace {

// Dotted-quad IPv4 only: four decimal parts 0..255, no leading zeros (so "010.0.0.1" is not read as octal
// by one tool and decimal by another), no shorthand forms such as "10.1".
std::optional<std::array<int, 4>> parse_ipv4(std::string_view text) {
  std::array<int, 4> parts{};
  std::size_t pos = 0;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (i > 0) {
      if (pos >= text.size() || text[pos] != '.') return std::nullopt;
      ++pos;
    }
    const std::size_t start = pos;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') ++pos;
    const std::size_t digits = pos - start;
    if (digits == 0 || digits > 3 || (digits > 1 && text[start] == '0')) return std::nullopt;
    int value = 0;
    std::from_chars(text.data() + start, text.data() + pos, value);
    if (value > 255) return std::nullopt;
    parts[i] = value;
  }
  if (pos != text.size()) return std::nullopt;
  return parts;
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

std::string describe_range(const RealRule& rule) {
  const bool has_max = rule.max != kUnbounded;
  if (!has_max) return fmt::format("{} {}", rule.min_open ? ">" : ">=", format_real(rule.min));
  return fmt::format("{}{}, {}{}", rule.min_open ? "(" : "[", format_real(rule.min), format_real(rule.max),
                     rule.max_open ? ")" : "]");
}

}  // namespace

const std::vector<std::string>& log_levels() {
  static const std::vector<std::string> kLevels{"trace", "debug", "info", "warn", "error", "off"};
  return kLevels;
}

const std::vector<std::string>& thread_names() {
  static const std::vector<std::string> kNames{"ingest", "perception", "perception-lane", "output"};
  return kNames;
}

std::optional<std::string> check(long long value, const IntRule& rule) {
  if (value >= rule.min && value <= rule.max) return std::nullopt;
  return fmt::format("out of range: {} (allowed {}..{})", value, rule.min, rule.max);
}

std::optional<std::string> check(double value, const RealRule& rule) {
  const bool above_min = rule.min_open ? value > rule.min : value >= rule.min;
  const bool below_max = rule.max_open ? value < rule.max : value <= rule.max;
  if (above_min && below_max) return std::nullopt;
  return fmt::format("out of range: {} (allowed {})", format_real(value), describe_range(rule));
}

std::optional<std::string> check(const std::string& value, const TextRule& rule) {
  if (rule.allowed == nullptr) return std::nullopt;
  for (const auto& name : *rule.allowed) {
    if (name == value) return std::nullopt;
  }
  return fmt::format("unknown {} '{}' (known: {})", rule.what, value, join(*rule.allowed));
}

std::optional<std::string> check(const std::string& value, AddressRule rule) {
  const bool optional = rule == AddressRule::kOptional || rule == AddressRule::kOptionalMulticast;
  if (optional && value.empty()) return std::nullopt;
  const auto parts = parse_ipv4(value);
  if (!parts) return fmt::format("not an IPv4 address: '{}'", value);
  const bool any = *parts == std::array<int, 4>{0, 0, 0, 0};
  const bool multicast = (*parts)[0] >= 224 && (*parts)[0] <= 239;
  switch (rule) {
    case AddressRule::kAny:
    case AddressRule::kOptional:
      return std::nullopt;
    case AddressRule::kOptionalMulticast:
      if (multicast) return std::nullopt;
      return fmt::format("not a multicast group (224.0.0.0 to 239.255.255.255): '{}'", value);
    case AddressRule::kDestination:
      if (!any) return std::nullopt;
      return fmt::format("not a destination address: '{}'", value);
    case AddressRule::kSource:
      if (!any && !multicast) return std::nullopt;
      return fmt::format("not a unicast sender address: '{}'", value);
  }
  return std::nullopt;
}

std::string format_real(double value) { return fmt::format("{}", value); }

std::string quote(std::string_view text) {
  std::string out = "\"";
  for (const char ch : text) {
    const auto byte = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (byte < 0x20 || byte == 0x7f) {
      out += fmt::format("\\x{:02x}", byte);
    } else {
      out += ch;
    }
  }
  out += '"';
  return out;
}

}  // namespace drivable::config::schema
