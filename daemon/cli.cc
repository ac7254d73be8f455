#include "daemon/cli.h"

#include <CLI/CLI.hpp>

#include <cstdio>

namespace drivable::daemon {

CliResult parse_cli(int argc, const char* const* argv) {
  CLI::App app{"drivabled: LiDAR drivable-area daemon. Decodes LiDAR UDP packets (or replays a pcap), finds the\n"
               "ground, obstacles, road and reachable area, and streams a drivable grid over UDP.",
               "drivabled"};
  CliOptions o;
  bool version = false;
  app.add_option("--config", o.config_path, "configuration file (YAML); default /etc/drivable/drivabled.yaml");
  app.add_option("--check-config", o.check_config_path,
                 "validate FILE, print the effective configuration with defaults filled in, and exit (78 if invalid)");
  app.add_option("--replay", o.replay_path, "replay a pcap/pcapng capture through the pipeline instead of live sockets");
  app.add_option("--speed", o.speed, "replay pace: max (every scan processed), realtime, or a factor such as 2")
      ->default_str("max");
  app.add_option("--sensor", o.sensor_model,
                 "with --replay and no --config: the capture's sensor model (e.g. vlp16), all else default");
  app.add_option("--calibration", o.calibration, "calibration file for --sensor");
  app.add_option("--mount", o.mount, "mounting pose for --sensor: X,Y,Z,ROLL,PITCH,YAW in metres and degrees");
  app.add_option("--output-pcap", o.output_pcap, "also write every output datagram into this pcap file");
  app.add_option("--report", o.report_json, "write the latency report as JSON here at exit (and an SVG plot beside it)");
  app.add_option("--cores", o.cores, "override stage cores, e.g. ingest=0,perception=1,output=1");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error or off");
  app.add_option("--lanes", o.lanes, "perception threads: 2 runs road and reachable side by side (default), 1 in order")
      ->check(CLI::Range(1, 2));
  app.add_flag("--version", version, "print the version and exit");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return CliResult{std::nullopt, rc == 0 ? kExitOk : kExitUsage};
  }
  if (version) {
    std::printf("drivabled %s\n", DRIVABLE_VERSION);
    return CliResult{std::nullopt, kExitOk};
  }
  if (!o.sensor_model.empty() && !o.config_path.empty()) {
    std::fprintf(stderr, "drivabled: --sensor replaces --config; give one of them\n");
    return CliResult{std::nullopt, kExitUsage};
  }
  if (!o.sensor_model.empty() && o.replay_path.empty()) {
    std::fprintf(stderr, "drivabled: --sensor is for --replay; a live sensor needs a --config file\n");
    return CliResult{std::nullopt, kExitUsage};
  }
  return CliResult{o, kExitOk};
}

}  // namespace drivable::daemon
