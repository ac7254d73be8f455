// YAML text -> Config: walks config/schema.h with a visitor that reads yaml-cpp nodes, checks types and
// per-field rules, reports unknown and duplicate keys, and records where each key was seen so that the
// cross-field checks (run afterwards on the Config) can name a line too.
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <tuple>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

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

// A quoted scalar ("600", '600') is a string in YAML; yaml-cpp tags it "!", plain scalars "?".
bool is_quoted(const YAML::Node& node) { return node.Tag() == "!"; }

std::string shown(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Null:
      return "nothing";
    case YAML::NodeType::Scalar:
      return is_quoted(node) ? fmt::format("the string \"{}\"", node.Scalar()) : fmt::format("'{}'", node.Scalar());
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

std::optional<long long> plain_integer(const YAML::Node& node) {
  if (!node.IsScalar() || is_quoted(node)) return std::nullopt;
  std::string_view text = node.Scalar();
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  long long value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

std::optional<double> plain_real(const YAML::Node& node) {
  if (!node.IsScalar() || is_quoted(node)) return std::nullopt;
  std::string_view text = node.Scalar();
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc{} || end != text.data() + text.size() || text.empty() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

// YAML 1.2 core schema booleans only; yes/no/on/off are refused rather than guessed.
std::optional<bool> plain_bool(const YAML::Node& node) {
  if (!node.IsScalar() || is_quoted(node)) return std::nullopt;
  const std::string& text = node.Scalar();
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  return std::nullopt;
}

class Reader {
 public:
  Reader(const std::string& file, std::vector<ConfigError>& errors, std::map<std::string, YAML::Mark>& seen)
      : file_(file), errors_(errors), seen_(seen) {}

  void read_document(const YAML::Node& root, Config& config) {
    if (root.IsNull() || !root.IsDefined()) {
      read_map(YAML::Node(YAML::NodeType::Map), "", config);
    } else if (!root.IsMap()) {
      error(root.Mark(), "", fmt::format("expected a map of sections at the top level, got {}", shown(root)));
    } else {
      read_map(root, "", config);
    }
  }

  template <std::integral T>
  void integer(std::string_view key, T& field, const IntRule& rule) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    const auto value = plain_integer(e->value);
    if (!value) return type_error(*e, "an integer");
    if (const auto why = schema::check(*value, rule)) return error(e->value.Mark(), path_of(key), *why);
    field = static_cast<T>(*value);
  }

  void real(std::string_view key, double& field, const RealRule& rule) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    const auto value = plain_real(e->value);
    if (!value) return type_error(*e, "a number");
    if (const auto why = schema::check(*value, rule)) return error(e->value.Mark(), path_of(key), *why);
    field = *value;
  }

  void optional_real(std::string_view key, std::optional<double>& field, const RealRule& rule) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    if (e->value.IsNull()) {
      field.reset();
      return;
    }
    const auto value = plain_real(e->value);
    if (!value) return type_error(*e, "a number or null");
    if (const auto why = schema::check(*value, rule)) return error(e->value.Mark(), path_of(key), *why);
    field = *value;
  }

  void flag(std::string_view key, bool& field) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    const auto value = plain_bool(e->value);
    if (!value) return type_error(*e, "true or false");
    field = *value;
  }

  void text(std::string_view key, std::string& field, const TextRule& rule) {
    const Entry* e = take(key);
    if (e == nullptr) {
      if (rule.required) missing(key);
      return;
    }
    const auto value = text_of(*e);
    if (!value) return;
    if (rule.required && value->empty()) return error(e->value.Mark(), path_of(key), "missing required value");
    if (const auto why = schema::check(*value, rule)) return error(e->value.Mark(), path_of(key), *why);
    field = *value;
  }

  void address(std::string_view key, std::string& field, AddressRule rule) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    const auto value = text_of(*e);
    if (!value) return;
    if (const auto why = schema::check(*value, rule)) return error(e->value.Mark(), path_of(key), *why);
    field = *value;
  }

  void addresses(std::string_view key, std::vector<std::string>& field, AddressRule rule) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    if (e->value.IsNull()) {
      field.clear();
      return;
    }
    if (!e->value.IsSequence()) return type_error(*e, "a list of IPv4 addresses");
    const std::string path = path_of(key);
    std::vector<std::string> values;
    for (std::size_t i = 0; i < e->value.size(); ++i) {
      const YAML::Node item = e->value[i];
      const std::string at = schema::item_path(path, i);
      seen_[at] = item.Mark();
      if (!item.IsScalar()) {
        error(item.Mark(), at, fmt::format("expected an IPv4 address, got {}", shown(item)));
      } else if (const auto why = schema::check(item.Scalar(), rule)) {
        error(item.Mark(), at, *why);
      } else {
        values.push_back(item.Scalar());
      }
    }
    field = std::move(values);
  }

  template <class E, std::size_t N>
  void choice(std::string_view key, E& field, const std::array<EnumName<E>, N>& names) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    if (!e->value.IsScalar()) return type_error(*e, "a name");
    std::string known;
    for (const auto& n : names) {
      if (n.name == e->value.Scalar()) {
        field = n.value;
        return;
      }
      known += known.empty() ? "" : ", ";
      known += n.name;
    }
    error(e->value.Mark(), path_of(key), fmt::format("unknown {} '{}' (known: {})", key, e->value.Scalar(), known));
  }

  template <class S>
  void section(std::string_view key, S& field) {
    const Entry* e = take(key);
    if (e == nullptr || e->value.IsNull()) return;  // absent or empty: every default kept
    if (!e->value.IsMap()) return type_error(*e, "a map");
    read_map(e->value, path_of(key), field);
  }

  template <class S>
  void optional_section(std::string_view key, std::optional<S>& field) {
    const Entry* e = take(key);
    if (e == nullptr) return;
    if (e->value.IsNull()) {
      field.reset();
      return;
    }
    if (!e->value.IsMap()) return type_error(*e, "a map or null");
    S value{};
    read_map(e->value, path_of(key), value);
    field = value;
  }

  template <class S>
  void list(std::string_view key, std::vector<S>& field, const ListRule& rule) {
    const Entry* e = take(key);
    if (e == nullptr) {
      if (rule.required) missing(key);
      return;
    }
    if (e->value.IsNull()) {
      field.clear();
    } else if (!e->value.IsSequence()) {
      return type_error(*e, "a list");
    } else {
      const std::string path = path_of(key);
      std::vector<S> values(e->value.size());
      for (std::size_t i = 0; i < values.size(); ++i) {
        const YAML::Node item = e->value[i];
        const std::string at = schema::item_path(path, i);
        seen_[at] = item.Mark();
        if (item.IsMap()) {
          read_map(item, at, values[i]);
        } else {
          error(item.Mark(), at, fmt::format("expected a map, got {}", shown(item)));
        }
      }
      field = std::move(values);
    }
    if (rule.required && field.empty()) error(e->value.Mark(), path_of(key), "needs at least one entry");
  }

 private:
  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
    bool used = false;
  };
  struct Frame {
    std::string path;
    YAML::Mark mark;
    std::vector<Entry> entries;
  };

  template <class S>
  void read_map(const YAML::Node& node, const std::string& path, S& value) {
    Frame frame{path, node.Mark(), {}};
    for (auto it = node.begin(); it != node.end(); ++it) {
      const YAML::Node key_node = it->first;
      if (!key_node.IsScalar()) {
        error(key_node.Mark(), path, fmt::format("a key must be a name, got {}", shown(key_node)));
        continue;
      }
      const std::string& key = key_node.Scalar();
      const auto earlier = std::find_if(frame.entries.begin(), frame.entries.end(),
                                        [&](const Entry& e) { return e.key == key; });
      if (earlier != frame.entries.end()) {
        error(key_node.Mark(), schema::child_path(path, key),
              fmt::format("duplicate key (first at line {}, column {})", earlier->key_node.Mark().line + 1,
                          earlier->key_node.Mark().column + 1));
        continue;
      }
      frame.entries.push_back(Entry{key, key_node, it->second, false});
    }
    frames_.push_back(std::move(frame));
    schema::describe(*this, value);
    for (const Entry& e : frames_.back().entries) {
      if (!e.used) error(e.key_node.Mark(), schema::child_path(path, e.key), "unknown key");
    }
    frames_.pop_back();
  }

  const Entry* take(std::string_view key) {
    for (Entry& e : frames_.back().entries) {
      if (e.key == key) {
        e.used = true;
        seen_[path_of(key)] = e.value.Mark();
        return &e;
      }
    }
    return nullptr;
  }

  // Strings: any scalar (a plain 123 is the text "123"); an empty value (`key:`) is the empty string.
  std::optional<std::string> text_of(const Entry& e) {
    if (e.value.IsNull()) return std::string();
    if (e.value.IsScalar()) return e.value.Scalar();
    type_error(e, "a string");
    return std::nullopt;
  }

  std::string path_of(std::string_view key) const { return schema::child_path(frames_.back().path, key); }

  // Located at the map that lacks the key; a missing top-level key has no better place than line 0.
  void missing(std::string_view key) {
    const Frame& frame = frames_.back();
    const YAML::Mark mark = frame.path.empty() ? YAML::Mark::null_mark() : frame.mark;
    error(mark, path_of(key), "missing required key");
  }

  void type_error(const Entry& e, std::string_view expected) {
    error(e.value.Mark(), path_of(e.key), fmt::format("expected {}, got {}", expected, shown(e.value)));
  }

  void error(const YAML::Mark& mark, const std::string& path, std::string reason) {
    errors_.push_back(ConfigError{file_, mark.line + 1, mark.column + 1, path, std::move(reason)});
  }

  const std::string& file_;
  std::vector<ConfigError>& errors_;
  std::map<std::string, YAML::Mark>& seen_;
  std::vector<Frame> frames_;
};

// A cross-field error names a key path; give it the line of that key, or of the nearest enclosing key that
// was written in the file (a defaulted key has no line of its own). Top-level keys that are absent stay 0.
void locate(ConfigError& error, const std::map<std::string, YAML::Mark>& seen) {
  std::string path = error.key_path;
  while (!path.empty()) {
    if (const auto it = seen.find(path); it != seen.end()) {
      error.line = it->second.line + 1;
      error.column = it->second.column + 1;
      return;
    }
    const auto cut = path.find_last_of(".[");
    if (cut == std::string::npos) return;
    path.resize(cut);
  }
}

// Sees where documents start, nothing else.
class DocumentStarts final : public YAML::EventHandler {
 public:
  std::vector<YAML::Mark> marks;
  void OnDocumentStart(const YAML::Mark& mark) override { marks.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

struct SecondDocument {
  int line;
  int column;
  bool syntax;  // not a real second document: the parser is stuck on a token
  std::string reason;
};

// The configuration is one document. YAML::LoadAll is not used to find out: on a stray ',' at the top level
// yaml-cpp 0.7 yields empty documents without end and LoadAll collects them until memory runs out
// (jbeder/yaml-cpp#1040, fixed after 0.7 by #1319). Looking at two documents at most is always bounded, and a
// second document that starts where the first did is that parser state.
std::optional<SecondDocument> second_document(std::string_view yaml_text) {
  std::istringstream in{std::string(yaml_text)};
  YAML::Parser parser(in);
  DocumentStarts starts;
  for (int i = 0; i < 2 && parser.HandleNextDocument(starts); ++i) {
  }
  if (starts.marks.size() < 2) return std::nullopt;
  const YAML::Mark& first = starts.marks[0];
  const YAML::Mark& second = starts.marks[1];
  if (second.pos == first.pos) {
    return SecondDocument{second.line, second.column, true, "YAML syntax error: unexpected ',' or other token"};
  }
  return SecondDocument{second.line, second.column, false,
                        "more than one YAML document; the configuration is one document"};
}

}  // namespace

std::string ConfigError::to_string() const {
  std::string out = file;
  if (line > 0) out += fmt::format(":{}:{}", line, column);
  out += ": ";
  if (!key_path.empty()) out += key_path + ": ";
  out += reason;
  return out;
}

LoadResult parse_config(std::string_view yaml_text, const std::string& file_name) {
  LoadResult result;
  result.config.source_file = file_name;
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
    if (const auto second = second_document(yaml_text)) {
      result.errors.push_back(ConfigError{file_name, second->line + 1, second->column + 1, "", second->reason});
      if (second->syntax) return result;
    }
  } catch (const YAML::Exception& e) {
    result.errors.push_back(
        ConfigError{file_name, e.mark.line + 1, e.mark.column + 1, "", "YAML syntax error: " + e.msg});
    return result;
  }
  std::map<std::string, YAML::Mark> seen;
  Reader reader(file_name, result.errors, seen);
  reader.read_document(root, result.config);
  apply_defaults(result.config);

  // A key already reported by the reader kept its default, so a cross-field complaint about it would mislead.
  for (ConfigError& error : schema::cross_check(result.config)) {
    const bool reported = std::any_of(result.errors.begin(), result.errors.end(),
                                      [&](const ConfigError& e) { return e.key_path == error.key_path; });
    if (reported) continue;
    error.file = file_name;
    locate(error, seen);
    result.errors.push_back(std::move(error));
  }
  std::stable_sort(result.errors.begin(), result.errors.end(), [](const ConfigError& a, const ConfigError& b) {
    const auto key = [](const ConfigError& e) { return std::make_tuple(e.line == 0, e.line, e.column); };
    return key(a) < key(b);
  });
  return result;
}

LoadResult load_config_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    LoadResult result;
    result.config.source_file = path;
    result.errors.push_back(ConfigError{path, 0, 0, "", fmt::format("cannot read the file: {}", std::strerror(errno))});
    return result;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_config(text.str(), path);
}

}  // namespace drivable::config
