// Where tests find their data. The shared/ folder (real captures, papers) sits beside the repository;
// the environment variable DRIVABLE_SHARED overrides the configured location.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace drivable::test {

std::filesystem::path source_dir();   // the repository root
std::filesystem::path binary_dir();   // the CMake build folder
// shared/ if it exists, else nullopt (callers use DRIVABLE_REQUIRE_SHARED to skip loudly).
std::optional<std::filesystem::path> shared_dir();
// shared/data/real/<relative> if it exists, else nullopt.
std::optional<std::filesystem::path> real_capture(const std::string& relative);

}  // namespace drivable::test

// Skips the current test with a message naming the missing file, printed to stderr so it is not silent.
#define DRIVABLE_REQUIRE_REAL_CAPTURE(var, relative)                                                  \
  const auto var##_opt = ::drivable::test::real_capture(relative);                                  \
  if (!var##_opt) {                                                                                 \
    std::fprintf(stderr, "\n*** SKIPPED: real capture '%s' not found (shared/ absent?) ***\n\n",   \
                 std::string(relative).c_str());                                                    \
    GTEST_SKIP() << "real capture " << (relative) << " not found: shared/ data absent";            \
  }                                                                                                 \
  const std::filesystem::path var = *var##_opt
