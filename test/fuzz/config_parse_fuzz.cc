// Fuzz target: any bytes as a configuration file. parse_config must return errors, never crash or hang, and a
// configuration it accepts must print (to_yaml) into text that parses back to the same configuration.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "config/loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto first = drivable::config::parse_config(text, "fuzz.yaml");
  if (!first.ok()) return 0;
  const auto again = drivable::config::parse_config(drivable::config::to_yaml(first.config), "fuzz-again.yaml");
  if (!again.ok()) std::abort();
  auto a = first.config;
  auto b = again.config;
  a.source_file.clear();
  b.source_file.clear();
  if (!(a == b)) std::abort();
  return 0;
}
