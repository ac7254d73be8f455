// SIGHUP classification: perception.* and logging.level change live; every other changed key needs a restart.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/loader.h"

namespace drivable::config {
namespace {

using Keys = std::vector<std::string>;

Config running() {
  Config c = default_config_for_sensor("vlp16", "");
  c.sensors[0].port = 2368;
  return c;
}

TEST(ConfigReload, SameConfigurationChangesNothing) {
  EXPECT_EQ(restart_required_changes(running(), running()), Keys{});
  EXPECT_EQ(changed_live_keys(running(), running()), Keys{});
}

TEST(ConfigReload, ThresholdsAndLogLevelChangeLive) {
  Config next = running();
  next.perception.obstacle_spread_m = 0.3;
  next.perception.fusion = FusionMethod::kVote2;
  next.perception.posterior_window = 9;
  next.perception.estimate_mount = false;
  next.logging.level = "debug";
  EXPECT_EQ(restart_required_changes(running(), next), Keys{});
  const Keys live{"logging.level", "perception.estimate_mount", "perception.fusion", "perception.obstacle_spread_m",
                  "perception.posterior_window"};
  EXPECT_EQ(changed_live_keys(running(), next), live);
}

TEST(ConfigReload, StartUpKeysNeedARestart) {
  Config next = running();
  next.grid.rows = 800;
  next.sensors[0].port = 2369;
  next.output.multicast_ttl = 3;
  next.logging.target = LogTarget::kConsole;
  next.logging.status_interval_s = 1.0;
  next.pose_input.port = 7500;
  next.runtime.lock_memory = false;
  next.perception.angle_smoothness = 0.5;  // live: not listed
  const Keys expected{"grid.rows",           "logging.status_interval_s", "logging.target", "output.multicast_ttl",
                      "pose_input.port",     "runtime.lock_memory",       "sensors[0].port"};
  EXPECT_EQ(restart_required_changes(running(), next), expected);
  EXPECT_EQ(changed_live_keys(running(), next), Keys{"perception.angle_smoothness"});
}

TEST(ConfigReload, ListsAndPosesAreNamedWhole) {
  Config added = running();
  added.sensors.push_back(SensorConfig{});
  added.sensors.back().model = "rs16";
  EXPECT_EQ(restart_required_changes(running(), added), Keys{"sensors"});
  EXPECT_EQ(restart_required_changes(added, running()), Keys{"sensors"});

  Config mounted = running();
  mounted.sensors[0].mount = Pose{0.0, 0.0, 1.8, 0.0, 0.0, 0.0};
  EXPECT_EQ(restart_required_changes(running(), mounted), Keys{"sensors[0].mount"});
  Config moved = mounted;
  moved.sensors[0].mount->z_m = 1.9;
  EXPECT_EQ(restart_required_changes(mounted, moved), Keys{"sensors[0].mount"});

  Config sources = running();
  sources.sensors[0].allowed_sources = {"10.0.0.7"};
  EXPECT_EQ(restart_required_changes(running(), sources), Keys{"sensors[0].allowed_sources"});

  Config pinned = running();
  pinned.runtime.threads[1].core = 3;
  EXPECT_EQ(restart_required_changes(running(), pinned), Keys{"runtime.threads[1].core"});
}

TEST(ConfigReload, DefaultsAreComparedFilledIn) {
  // A file that leaves the threads out and one that lists the defaults describe the same running daemon.
  Config implicit = running();
  implicit.runtime.threads.clear();
  EXPECT_EQ(restart_required_changes(implicit, running()), Keys{});
}

TEST(ConfigReload, ReloadedFilesAreClassifiedToo) {
  const LoadResult before = parse_config("sensors:\n  - model: vlp16\nperception:\n  fusion_lambda: 1.2\n", "a.yaml");
  const LoadResult live = parse_config("sensors:\n  - model: vlp16\nperception:\n  fusion_lambda: 1.4\n", "a.yaml");
  const LoadResult restart = parse_config("sensors:\n  - model: vlp16\n    rpm: 1200\n", "a.yaml");
  ASSERT_TRUE(before.ok() && live.ok() && restart.ok());
  EXPECT_EQ(restart_required_changes(before.config, live.config), Keys{});
  EXPECT_EQ(restart_required_changes(before.config, restart.config), Keys{"sensors[0].rpm"});
}

}  // namespace
}  // namespace drivable::config
