// End-to-end checks of the daemon binary's life cycle under a harness that plays systemd's notify socket:
// configuration errors (exit 78, file:line:column, all errors at once), --check-config, READY/STATUS/WATCHDOG,
// SIGHUP reload rules and SIGTERM shutdown.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

#include "test/support/notify_socket.h"
#include "test/support/process.h"
#include "test/support/temp_dir.h"
#include "test/support/test_paths.h"

namespace drivable::test {
namespace {

using namespace std::chrono_literals;

std::string drivabled() { return (binary_dir() / "daemon" / "drivabled").string(); }

// A port per test process so parallel ctest runs do not collide.
uint16_t test_port(int offset) { return static_cast<uint16_t>(20000 + (getpid() % 20000) + offset); }

std::string live_config(uint16_t sensor_port, uint16_t out_port, double obstacle_spread) {
  return "sensors:\n"
         "  - model: vlp16\n"
         "    bind_address: 127.0.0.1\n"
         "    port: " + std::to_string(sensor_port) + "\n"
         "    aux_port: 65535\n"
         "grid:\n"
         "  rows: 200\n"
         "  cols: 200\n"
         "  vehicle_row: 100\n"
         "  vehicle_col: 100\n"
         "perception:\n"
         "  obstacle_spread_m: " + std::to_string(obstacle_spread) + "\n"
         "output:\n"
         "  destination: 127.0.0.1\n"
         "  port: " + std::to_string(out_port) + "\n"
         "runtime:\n"
         "  lock_memory: false\n"
         "logging:\n"
         "  target: console\n"
         "  status_interval_s: 0.2\n";
}

TEST(DrivabledConfig, BadConfigurationExits78NamingFileLineAndKey) {
  TempDir dir;
  const auto path = dir.write("bad.yaml",
                              "sensors:\n"
                              "  - model: vlp16\n"
                              "    colour: red\n"
                              "    port: 70000\n");
  const auto r = run_process({drivabled(), "--config", path}, 30s);
  EXPECT_EQ(r.exit_code, 78) << r.err;
  EXPECT_NE(r.err.find(path + ":3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sensors[0].colour"), std::string::npos) << r.err;
  // Both problems in one run, not just the first.
  EXPECT_NE(r.err.find(path + ":4:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sensors[0].port"), std::string::npos) << r.err;
}

TEST(DrivabledConfig, CheckConfigOfBadFileExits78) {
  TempDir dir;
  const auto path = dir.write("bad.yaml", "sensors:\n  - model: vlp16\n    colour: red\n");
  const auto r = run_process({drivabled(), "--check-config", path}, 30s);
  EXPECT_EQ(r.exit_code, 78);
  EXPECT_NE(r.err.find("sensors[0].colour"), std::string::npos) << r.err;
}

TEST(DrivabledConfig, MissingConfigurationFileExits78) {
  const auto r = run_process({drivabled(), "--config", "/nonexistent/drivabled.yaml"}, 30s);
  EXPECT_EQ(r.exit_code, 78);
  EXPECT_NE(r.err.find("/nonexistent/drivabled.yaml"), std::string::npos) << r.err;
}

TEST(DrivabledConfig, CheckConfigPrintsEffectiveConfigurationWithDefaults) {
  TempDir dir;
  const auto path = dir.write("min.yaml", "sensors:\n  - model: hdl32e\n");
  const auto r = run_process({drivabled(), "--check-config", path}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Defaults filled in: the grid geometry of the paper and the model given.
  EXPECT_NE(r.out.find("hdl32e"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("750"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("perception"), std::string::npos) << r.out;
}

TEST(DrivabledConfig, ShippedDefaultConfigurationIsValid) {
  const auto r = run_process({drivabled(), "--check-config", (source_dir() / "config" / "drivabled.yaml").string()}, 30s);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

TEST(DrivabledCli, VersionAndUsage) {
  const auto v = run_process({drivabled(), "--version"}, 10s);
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("drivabled "), std::string::npos);
  const auto bad = run_process({drivabled(), "--no-such-option"}, 10s);
  EXPECT_EQ(bad.exit_code, 64);
}

TEST(DrivabledLifecycle, ReportsReadyStatusWatchdogAndStopsWithinOneSecondOnSigterm) {
  TempDir dir;
  const auto path = dir.write("live.yaml", live_config(test_port(0), test_port(1), 0.15));
  NotifySocket notify;
  ChildProcess child({drivabled(), "--config", path}, {notify.env(), "WATCHDOG_USEC=200000"});
  ASSERT_TRUE(notify.wait_for("READY=1", 20s)) << "no READY=1";
  EXPECT_TRUE(notify.wait_for("STATUS=", 5s));
  // The pipeline threads run idle loops without input; their progress must keep feeding the watchdog.
  EXPECT_TRUE(notify.wait_for("WATCHDOG=1", 5s));
  const auto stop_sent = std::chrono::steady_clock::now();
  child.send_signal(SIGTERM);
  const auto r = child.wait_for(1000ms);
  ASSERT_TRUE(r.has_value()) << "still running 1 s after SIGTERM";
  EXPECT_EQ(r->exit_code, 0) << r->err;
  EXPECT_LT(std::chrono::steady_clock::now() - stop_sent, 1100ms);
  notify.drain();
  bool stopping = false;
  for (const auto& m : notify.messages()) stopping = stopping || m.find("STOPPING=1") != std::string::npos;
  EXPECT_TRUE(stopping);
}

TEST(DrivabledLifecycle, SighupAppliesThresholdsAndRefusesChangesThatNeedARestart) {
  TempDir dir;
  const uint16_t port = test_port(2);
  const auto path = dir.write("live.yaml", live_config(port, test_port(3), 0.15));
  NotifySocket notify;
  ChildProcess child({drivabled(), "--config", path}, {notify.env()});
  ASSERT_TRUE(notify.wait_for("READY=1", 20s));

  dir.write("live.yaml", live_config(port, test_port(3), 0.25));
  child.send_signal(SIGHUP);
  ASSERT_TRUE(notify.wait_for("RELOADING=1", 5s));
  std::this_thread::sleep_for(300ms);

  dir.write("live.yaml", live_config(static_cast<uint16_t>(port + 7), test_port(3), 0.25));
  child.send_signal(SIGHUP);
  std::this_thread::sleep_for(500ms);

  child.send_signal(SIGTERM);
  const auto r = child.wait_for(5s);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 0) << r->err;
  EXPECT_NE(r->err.find("perception.obstacle_spread_m"), std::string::npos) << r->err;  // applied live
  EXPECT_NE(r->err.find("needs a restart"), std::string::npos) << r->err;             // port change refused
  EXPECT_NE(r->err.find("sensors[0].port"), std::string::npos) << r->err;
}

}  // namespace
}  // namespace drivable::test
