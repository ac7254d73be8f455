// The shipped unit must pass systemd's own checks: `systemd-analyze verify` and an exposure score of at most 2.0
// from `systemd-analyze security --offline=true`.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "test/support/process.h"
#include "test/support/test_paths.h"

namespace drivable::test {
namespace {

std::string unit_path() { return (binary_dir() / "systemd" / "test" / "drivabled.service").string(); }

TEST(SystemdUnit, VerifyPasses) {
  const auto r = run_process({"/usr/bin/systemd-analyze", "verify", unit_path()}, std::chrono::seconds(60));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  // verify prints warnings for doubtful settings even when it exits 0.
  EXPECT_EQ(r.err.find("Unknown"), std::string::npos) << r.err;
}

TEST(SystemdUnit, SecurityExposureAtMostTwo) {
  const auto r = run_process({"/usr/bin/systemd-analyze", "security", "--offline=true", "--no-pager", unit_path()},
                             std::chrono::seconds(60));
  const std::string all = r.out + r.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(all, m, std::regex(R"(Overall exposure level for drivabled\.service: ([0-9.]+))")))
      << all;
  const double exposure = std::stod(m[1].str());
  EXPECT_LE(exposure, 2.0) << all;
}

TEST(SystemdUnit, RunsAsDedicatedUserWithOnlyRealtimeCapabilities) {
  const std::string unit = read_file(unit_path());
  EXPECT_NE(unit.find("Type=notify"), std::string::npos);
  EXPECT_NE(unit.find("User=drivable"), std::string::npos);
  EXPECT_NE(unit.find("CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK\n"), std::string::npos);
  EXPECT_NE(unit.find("WatchdogSec="), std::string::npos);
  const std::string sysusers = read_file((source_dir() / "systemd" / "drivable.sysusers.conf").string());
  EXPECT_NE(sysusers.find("u drivable "), std::string::npos);
}

}  // namespace
}  // namespace drivable::test
