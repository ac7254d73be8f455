#include "test/support/test_paths.h"

#include <cstdlib>

namespace drivable::test {

std::filesystem::path source_dir() { return DRIVABLE_SOURCE_DIR; }
std::filesystem::path binary_dir() { return DRIVABLE_BINARY_DIR; }

std::optional<std::filesystem::path> shared_dir() {
  if (const char* env = std::getenv("DRIVABLE_SHARED"); env != nullptr && *env != '\0') {
    if (std::filesystem::is_directory(env)) return std::filesystem::path(env);
  }
  std::filesystem::path configured = DRIVABLE_SHARED_DIR;
  if (std::filesystem::is_directory(configured)) return configured;
  return std::nullopt;
}

std::optional<std::filesystem::path> real_capture(const std::string& relative) {
  auto shared = shared_dir();
  if (!shared) return std::nullopt;
  auto p = *shared / "data" / "real" / relative;
  if (!std::filesystem::exists(p)) return std::nullopt;
  return p;
}

}  // namespace drivable::test
